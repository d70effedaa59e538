//! Compile-fail tests: each mistake in a spec is a compile error at the offending token (the
//! valid spec that compiles and runs is the `oscillator` module).
//! The `.stderr` files were written by `TRYBUILD=overwrite` and then checked by hand: each
//! names the mistake and points at the token that makes it.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
