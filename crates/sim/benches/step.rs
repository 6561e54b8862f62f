//! Step benchmarks (filled in below).

fn main() {}
