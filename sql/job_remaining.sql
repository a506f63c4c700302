-- job_remaining: whether any job is still pending or running (for `work --until-empty`).
--
-- Both partial indexes answer this without touching done rows.
--
-- No parameters. Returns: remaining boolean
SELECT EXISTS (SELECT 1 FROM tetto.job WHERE state = 'pending')
    OR EXISTS (SELECT 1 FROM tetto.job WHERE state = 'running') AS remaining
