apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - secret.yaml
  - deployment.yaml
  - keda-scaledobject.yaml
