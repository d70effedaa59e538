//! Compile tests: a valid spec compiles and runs with only the documented dependencies
//! (`tests/pass`); each mistake in a spec is a compile error at the offending token.
//! The `.stderr` files were written by `TRYBUILD=overwrite` and then checked by hand: each
//! names the mistake and points at the token that makes it.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/pass/*.rs");
}
