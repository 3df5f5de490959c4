//! Strahl benchmarks live in benches/.
