//! Embeds the browser playground when `scripts/build-playground` has
//! written it (`target/playground/playground.html` of the workspace, or the
//! file `FORMCTL_PLAYGROUND_HTML` names): `formctl playground` then writes
//! it; without it the command says how to build it.

use std::path::PathBuf;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(formctl_playground)");
    println!("cargo::rerun-if-env-changed=FORMCTL_PLAYGROUND_HTML");
    let page = std::env::var_os("FORMCTL_PLAYGROUND_HTML")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../target/playground/playground.html")
        });
    if !page.is_file() {
        // A missing file would make cargo rerun this script, and rebuild
        // formctl, on every build: watch this file instead, which
        // scripts/build-playground touches once the page is written, so
        // that the next build embeds it.
        println!("cargo::rerun-if-changed=build.rs");
        return;
    }
    println!("cargo::rerun-if-changed={}", page.display());
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::copy(&page, out.join("playground.html")).expect("cannot copy the playground page");
    println!("cargo::rustc-cfg=formctl_playground");
}
