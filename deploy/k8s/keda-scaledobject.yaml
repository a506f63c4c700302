# Scale the workers on the number of claimable jobs (KEDA's postgresql scaler).
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: tetto-worker
spec:
  scaleTargetRef:
    name: tetto-worker
  minReplicaCount: 0
  maxReplicaCount: 50
  pollingInterval: 15
  cooldownPeriod: 120
  triggers:
    - type: postgresql
      metadata:
        # About 500 pending buildings per worker.
        targetQueryValue: "500"
        # tetto.queue_status reads kept counts (schema V10): cheap at any queue size.
        query: "SELECT ready FROM tetto.queue_status"
      authenticationRef:
        name: tetto-db
---
apiVersion: keda.sh/v1alpha1
kind: TriggerAuthentication
metadata:
  name: tetto-db
spec:
  secretTargetRef:
    - parameter: connection
      name: tetto-db
      key: DATABASE_URL
