//! Placeholder until the closed-loop tuning cost lands (same commit series).

fn main() {}
