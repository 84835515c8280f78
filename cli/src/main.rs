//! The `adversar` command line.

fn main() {}
