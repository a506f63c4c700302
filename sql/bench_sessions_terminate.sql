-- bench_sessions_terminate: cuts every session of the current database but this one
-- (a chaos bench's restart on a server that is not its own). No parameters.
-- Returns terminated bigint.
SELECT count(*) FILTER (WHERE pg_terminate_backend(pid)) AS terminated
FROM pg_stat_activity
WHERE datname = current_database() AND pid <> pg_backend_pid()
