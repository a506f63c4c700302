-- job_listen: wake this session when jobs become pending (tetto.queue_footprints
-- notifies the channel; the name is db::queue::CHANNEL).
LISTEN tetto_jobs
