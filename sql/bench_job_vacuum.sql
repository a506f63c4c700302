-- bench_job_vacuum: fresh planner statistics and visibility after a bench reset. No
-- parameters. VACUUM cannot run inside a transaction: send it on its own.
VACUUM ANALYZE tetto.job
