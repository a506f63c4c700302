# tetto workers. PostgreSQL is the only coordinator: scale freely (KEDA does it on the
# number of pending jobs, see keda-scaledobject.yaml). Behind a transaction-pooling
# PgBouncer add "--poll-only" to the args (LISTEN needs session pooling).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: tetto-worker
  labels:
    app.kubernetes.io/name: tetto-worker
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: tetto-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tetto-worker
    spec:
      # The worker drains on SIGTERM: it finishes or releases its jobs, then exits 0.
      terminationGracePeriodSeconds: 60
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: worker
          image: tetto:latest
          args: ["work", "--threads", "2", "--log-format", "json"]
          envFrom:
            - secretRef:
                name: tetto-db
          resources:
            requests:
              cpu: "2"
              memory: 300Mi
            limits:
              memory: 600Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
