-- database_drop: removes a scratch database, closing its sessions.
-- {name} is replaced by the quoted database name (identifiers cannot be parameters).
DROP DATABASE IF EXISTS {name} WITH (FORCE)
