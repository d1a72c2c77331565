//! Without the counting allocator installed, the assertion refuses to run
//! rather than pass on a count that is always zero.

#[test]
#[should_panic(expected = "is not this binary's #[global_allocator]")]
fn the_assertion_refuses_to_run_without_the_counting_allocator() {
    qtra_testkit::assert_allocates_nothing("anything", || ());
}
