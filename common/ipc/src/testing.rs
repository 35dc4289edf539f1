//! Test isolation (RUNTIME.md §A.12): a unique iceoryx2 prefix per test, passed to in-process
//! nodes and to spawned service binaries (through [`crate::PREFIX_ENV`] or a flag), and removal
//! of the files the prefix leaves in `/dev/shm` and iceoryx2's root path (§0.6: every prefix
//! leaks a small `…global_mgmt` file even after a clean exit).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use crate::IpcContext;

/// A unique prefix for one test; its leftover files are removed on drop.
#[derive(Debug)]
pub struct IsolatedPrefix {
    context: IpcContext,
    prefix: String,
    root: PathBuf,
}

impl IsolatedPrefix {
    /// A fresh prefix `sgt_<tag>_<pid>_<n>_` (tag truncated to 6 characters).
    ///
    /// # Panics
    ///
    /// Never for tags of `[A-Za-z0-9_]`; a tag with other characters is replaced by `t`.
    pub fn new(tag: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let tag: String = if tag.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
            tag.chars().take(6).collect()
        } else {
            "t".to_owned()
        };
        let prefix = format!(
            "sgt_{tag}_{}_{}_",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        );
        let context = match IpcContext::new(Some(&prefix)) {
            Ok(c) => c,
            Err(e) => panic!("test prefix {prefix:?} is invalid: {e}"),
        };
        let root = PathBuf::from(context.config().global.root_path().to_string());
        Self {
            context,
            prefix,
            root,
        }
    }

    /// The context to build in-process nodes with.
    pub fn context(&self) -> &IpcContext {
        &self.context
    }

    /// The prefix, to pass to spawned processes.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Paths under `/dev/shm` and iceoryx2's root path whose names start with the prefix.
    pub fn leftovers(&self) -> Vec<PathBuf> {
        let shm = Path::new("/dev/shm");
        let mut found = Vec::new();
        let mut stack = vec![shm.to_path_buf(), self.root.clone()];
        while let Some(dir) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                let path = entry.path();
                if entry
                    .file_name()
                    .to_string_lossy()
                    .starts_with(&self.prefix)
                {
                    found.push(path);
                } else if dir != shm && entry.file_type().is_ok_and(|t| t.is_dir()) {
                    stack.push(path);
                }
            }
        }
        found
    }

    /// Removes every leftover of this prefix (call after its nodes and processes are gone).
    pub fn cleanup(&self) {
        for path in self.leftovers() {
            if path.is_dir() {
                let _ = std::fs::remove_dir_all(&path);
            } else {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
}

impl Drop for IsolatedPrefix {
    fn drop(&mut self) {
        self.cleanup();
    }
}
