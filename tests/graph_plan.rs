//! Device-free tests of the frame graph.
#[test]
fn smoke() {}
