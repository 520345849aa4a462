//! Watching the scene's files for changes by polling their metadata (no
//! file-notification dependency).
//!
//! The watch list is a list of paths: the scene file now, and the meshes it
//! references once scenes can reference meshes. A file counts as changed
//! when its modification time or length differs from the last poll, or
//! when it appears or disappears; editors that save by writing a new file
//! and renaming it over the old one are seen the same way.

use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime};

/// How often the files are polled.
pub const POLL_INTERVAL: Duration = Duration::from_millis(250);

/// What identifies one version of a file: modification time and length,
/// `None` while the file cannot be read.
type Stamp = Option<(SystemTime, u64)>;

fn stamp(path: &PathBuf) -> Stamp {
    let meta = std::fs::metadata(path).ok()?;
    Some((meta.modified().ok()?, meta.len()))
}

/// Polls a list of files.
#[derive(Debug)]
pub struct Watcher {
    files: Vec<(PathBuf, Stamp)>,
    next_poll: Instant,
}

impl Watcher {
    /// Watches `paths`, taking their current state as seen.
    pub fn new(paths: Vec<PathBuf>) -> Self {
        let files = paths.into_iter().map(|p| (p.clone(), stamp(&p))).collect();
        Self { files, next_poll: Instant::now() + POLL_INTERVAL }
    }

    /// The files watched.
    pub fn paths(&self) -> impl Iterator<Item = &PathBuf> {
        self.files.iter().map(|(p, _)| p)
    }

    /// When the next poll is due.
    pub fn next_poll(&self) -> Instant {
        self.next_poll
    }

    /// Polls when due (at most every [`POLL_INTERVAL`]); returns whether
    /// any file changed since the last poll.
    pub fn poll(&mut self, now: Instant) -> bool {
        if now < self.next_poll {
            return false;
        }
        self.next_poll = now + POLL_INTERVAL;
        self.check()
    }

    /// Checks every file now; returns whether any changed.
    pub fn check(&mut self) -> bool {
        let mut changed = false;
        for (path, seen) in &mut self.files {
            let now = stamp(path);
            if now != *seen {
                *seen = now;
                changed = true;
            }
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edits_renames_and_removals_are_seen() {
        let dir = crate::testing::Scratch::new("watch");
        let file = dir.join("scene.toml");
        std::fs::write(&file, "a = 1\n").unwrap();
        let mut w = Watcher::new(vec![file.clone()]);
        assert!(!w.check(), "nothing changed yet");

        // A longer file
        std::fs::write(&file, "a = 12\n").unwrap();
        assert!(w.check());
        assert!(!w.check(), "a change is reported once");

        // Replaced by rename, same length
        let tmp = dir.join("new.toml");
        std::fs::write(&tmp, "a = 13\n").unwrap();
        let later = SystemTime::now() + Duration::from_secs(5);
        std::fs::File::options().write(true).open(&tmp).unwrap().set_modified(later).unwrap();
        std::fs::rename(&tmp, &file).unwrap();
        assert!(w.check());

        // Removed, then back
        std::fs::remove_file(&file).unwrap();
        assert!(w.check());
        std::fs::write(&file, "a = 1\n").unwrap();
        assert!(w.check());

        // Polling is rate-limited
        std::fs::write(&file, "a = 100\n").unwrap();
        let now = Instant::now();
        let mut w2 = Watcher::new(vec![file.clone()]);
        std::fs::write(&file, "a = 1000\n").unwrap();
        assert!(!w2.poll(now), "not due yet");
        assert!(w2.poll(Instant::now() + 2 * POLL_INTERVAL));
    }
}
