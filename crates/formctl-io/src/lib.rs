//! formctl-io: scenario files, writers and plots (filled by the CLI issue).
#![warn(missing_docs)]
