//! The worker: claim -> reconstruct -> store, leases, heartbeats, shutdown.
