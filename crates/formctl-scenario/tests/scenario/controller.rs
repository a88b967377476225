//! `[controller]`: the gains.

use super::*;

// -------------------------------------------------------------- gains

#[test]
fn non_positive_lambda_and_gamma() {
    assert_error(
        &with(
            "controller",
            "lambda = 0.0\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
        ),
        "controller.lambda",
        "> 0",
    );
    assert_error(
        &with(
            "controller",
            "lambda = 0.5\ngamma = -1.0\nmu = -1.0\nc = 1.1\n",
        ),
        "controller.gamma",
        "> 0",
    );
}

#[test]
fn mu_zero_is_refused() {
    assert_error(
        &with(
            "controller",
            "lambda = 0.5\ngamma = 1.0\nmu = 0.0\nc = 1.1\n",
        ),
        "controller.mu",
        "non-zero",
    );
}

#[test]
fn missing_gain_and_missing_table() {
    assert_error(
        &with("controller", "lambda = 0.5\ngamma = 1.0\nmu = -1.0\n"),
        "controller.c",
        "missing",
    );
    assert_error(&doc(&[("controller", None)]), "controller", "missing table");
    assert_error(&doc(&[("name", None)]), "name", "missing");
}
