# The connection for the workers. Replace the URL (or create the secret with
#   kubectl create secret generic tetto-db --from-literal=DATABASE_URL=postgres://...).
# Use sslmode=verify-full against a managed PostgreSQL.
apiVersion: v1
kind: Secret
metadata:
  name: tetto-db
type: Opaque
stringData:
  DATABASE_URL: postgres://tetto_worker:change-me@postgres.example.internal:5432/tetto?sslmode=require
