//! `skipped` passes outside CI and fails under it (`CI` set): a binary of its own, so setting
//! the variable reaches no other test.

use test_support::skipped;

#[test]
fn skipped_passes_outside_ci_and_fails_under_it() {
    std::env::remove_var("CI");
    skipped("outside", "a prerequisite this test lacks");
    std::env::set_var("CI", "1");
    let under_ci = std::panic::catch_unwind(|| skipped("under-ci", "chromium missing"));
    std::env::remove_var("CI");
    let message = under_ci.expect_err("a skip under CI must fail the test");
    let message = message
        .downcast_ref::<String>()
        .cloned()
        .unwrap_or_default();
    assert!(
        message.contains("under-ci cannot run under CI: chromium missing"),
        "{message}"
    );
}
