//! The benchmarks' deterministic random numbers: the core's xorshift64 (13, 7, 17).

pub use meshcolors::rng::XorShift64;
