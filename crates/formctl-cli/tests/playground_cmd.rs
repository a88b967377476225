//! `formctl playground`: writes the page `scripts/build-playground` made,
//! when this build embedded it, else says how to build it.

use crate::common::{Scratch, formctl};
use std::path::Path;

#[test]
fn playground_writes_the_built_page_or_says_how_to_build_it() {
    let scratch = Scratch::new("playground");
    let out = scratch.path("page.html");
    let run = formctl(&["playground", "--out", out.to_str().unwrap()]);
    let built =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/playground/playground.html");
    if run.code == 0 {
        let page = std::fs::read(&out).unwrap();
        assert!(
            run.stdout.contains(&format!("({} bytes)", page.len())),
            "{}",
            run.stdout
        );
        let text = String::from_utf8(page).unwrap();
        assert!(text.starts_with("<!DOCTYPE html>") && text.contains("id=\"formctl-wasm\""));
        // Offline: nothing is fetched (no external script, style or font).
        for fetch in ["src=\"http", "href=\"http", "@import", "url(http"] {
            assert!(!text.contains(fetch), "the page fetches something: {fetch}");
        }
        // The page embedded is the one built, when it is still there
        // unchanged (a page built after this binary differs).
        if let Ok(file) = std::fs::read_to_string(&built)
            && file.len() == text.len()
        {
            assert_eq!(file, text);
        }
    } else {
        run.expect_code(1).stderr_has(&[
            "built without the playground page",
            "scripts/build-playground",
        ]);
        assert!(!out.exists(), "nothing written");
        assert!(
            !std::env::var("FORMCTL_REQUIRE_PLAYGROUND").is_ok_and(|v| v == "1"),
            "FORMCTL_REQUIRE_PLAYGROUND=1, but this formctl does not embed the page: {}",
            run.stderr
        );
    }
}
