-- bench_reprocess_all: every footprint queued again in one transaction, as a SQL user
-- calls it (tetto.reprocess_all()), to set beside the batched `tetto reprocess --all`.
-- No parameters. Returns: queued integer
SELECT tetto.reprocess_all() AS queued
