//! Criterion benchmark of one surrogate query (filled in with the evaluator).
fn main() {}
