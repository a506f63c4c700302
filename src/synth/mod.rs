//! Synthetic towns with exact truth: footprints, LiDAR points and a DTM, for tests, benchmarks and the demo.
