-- bench_job_vacuum_stats: what (auto)vacuum has seen of tetto.job.
-- No parameters.
-- Returns: live bigint, dead bigint, autovacuums bigint, autoanalyzes bigint
SELECT n_live_tup AS live, n_dead_tup AS dead, autovacuum_count AS autovacuums,
       autoanalyze_count AS autoanalyzes
FROM pg_stat_user_tables
WHERE schemaname = 'tetto' AND relname = 'job'
