//! Structured fuzzing of the scene loader and the mesh importers: the
//! generators, and the runners that hold the loaders to their contract.
//!
//! The generators start from real files and mutate them by structure:
//! [`scene::SceneFuzzer`] edits the `toml` value tree of the shipped scenes
//! and of a few small seeds (values of other types, extreme numbers, NaN
//! and infinity in every spelling, keys from the format's tables added and
//! removed, deep CSG trees, thousands of objects, singular transforms), then
//! sometimes the text's bytes; [`mesh::MeshFuzzer`] edits the tokens of the
//! OBJ, MTL and PLY files and the JSON, chunks and buffers of the glTF
//! files under `tests/data/meshes/`. Each case draws from its own stream
//! ([`case_rng`]), so a run's seed and a case's index reproduce it.
//!
//! The contract, checked by the runners: a loader returns a value or an
//! error, never panics, answers within a time limit, and says what is wrong
//! on one line naming the file. [`run_in_process`] calls a loader (passed
//! in: this layer sits below the scene and mesh modules) on a thread of its
//! own with the stack the binary's main thread has; [`run_binary`] runs
//! `glint render --cpu` on a small image, kills it past a limit, and checks
//! its exit status (0 or 2), its stderr (one `error: ` line, after any
//! warnings) and the output folder (the image after success, nothing at all
//! after an error).

pub mod mesh;
pub mod scene;

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::Rng;
use crate::sampling::pcg_hash;

/// The stack of a loader's thread: the size Linux gives the main thread,
/// where the binary loads scenes, so that a deep input overflows here
/// exactly when it would there.
pub const LOADER_STACK: usize = 8 << 20;

/// The image size, samples and ray depth of [`run_binary`]'s renders,
/// small enough that any scene the generators make renders in moments.
pub const RENDER_FLAGS: [&str; 9] =
    ["render", "--cpu", "--width", "16", "--height", "16", "--spp", "1", "--max-depth=4"];

/// What a case is fed to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The scene loader (`Scene::parse`, or the binary on a scene file).
    Scene,
    /// A mesh importer (`mesh::load`, or the binary on a model file).
    Mesh,
}

/// One generated input: files written into a folder of the [`Workspace`].
#[derive(Clone, Debug)]
pub struct Case {
    /// What loads it.
    pub target: Target,
    /// The seed file and the mutations made to it, for reports.
    pub label: String,
    /// The folder the files go in, relative to the workspace: the seed's
    /// own, so that its relative references still resolve.
    pub dir: PathBuf,
    /// Each file's name and contents; the first is the one loaded.
    pub files: Vec<(String, Vec<u8>)>,
}

impl Case {
    /// The name of the file loaded.
    pub fn main_file(&self) -> &str {
        &self.files[0].0
    }

    /// The contents of the file loaded.
    pub fn main_bytes(&self) -> &[u8] {
        &self.files[0].1
    }

    /// Where the file loaded lies in `ws`.
    pub fn path(&self, ws: &Workspace) -> PathBuf {
        ws.root.join(&self.dir).join(self.main_file())
    }

    /// Writes the case's files into `folder` (for keeping a failing case).
    pub fn save(&self, folder: &Path) -> io::Result<()> {
        std::fs::create_dir_all(folder)?;
        for (name, bytes) in &self.files {
            std::fs::write(folder.join(name), bytes)?;
        }
        std::fs::write(folder.join("case.txt"), format!("{}\nfolder: {}\n", self.label, self.dir.display()))
    }
}

/// The stream case `index` of the run seeded `seed` draws from.
pub fn case_rng(seed: u32, index: u64) -> Rng {
    #[expect(clippy::cast_possible_truncation, reason = "the two halves of the index are hashed apart")]
    let (low, high) = (index as u32, (index >> 32) as u32);
    Rng(pcg_hash(pcg_hash(seed ^ 0x5eed_f022) ^ low) ^ pcg_hash(high))
}

/// A scratch copy of what cases refer to: the repository's `scenes/` as
/// `scenes/` and its `tests/data/meshes/` as `meshes/`, with an empty
/// `out/` that [`run_binary`] renders into. Cases write their files beside
/// the copies of their seeds and remove them afterwards.
#[derive(Debug)]
pub struct Workspace {
    root: PathBuf,
}

impl Workspace {
    /// Fills the empty folder `root` from the repository at `repo`.
    pub fn new(root: &Path, repo: &Path) -> io::Result<Workspace> {
        copy_tree(&repo.join("scenes"), &root.join("scenes"))?;
        copy_tree(&repo.join("tests/data/meshes"), &root.join("meshes"))?;
        std::fs::create_dir_all(root.join("out"))?;
        Ok(Workspace { root: root.to_path_buf() })
    }

    /// The folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    fn write(&self, case: &Case) {
        let dir = self.root.join(&case.dir);
        for (name, bytes) in &case.files {
            let path = dir.join(name);
            std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        }
    }

    fn remove(&self, case: &Case) {
        for (name, _) in &case.files {
            let _ = std::fs::remove_file(self.root.join(&case.dir).join(name));
        }
    }
}

/// Copies the folder `from` into `to`, recursively.
fn copy_tree(from: &Path, to: &Path) -> io::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_tree(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), &target)?;
        }
    }
    Ok(())
}

/// Runs `f` on a thread with a 256 MiB stack: generating a case, writing
/// its tree out and dropping it recurse as deep as the tree nests, and the
/// generators nest trees thousands deep.
pub fn with_stack<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|scope| {
        let thread = std::thread::Builder::new()
            .name("fuzz".to_string())
            .stack_size(256 << 20)
            .spawn_scoped(scope, f)
            .expect("the fuzzing thread must start");
        thread.join().unwrap_or_else(|payload| std::panic::resume_unwind(payload))
    })
}

/// The file of the workspace naming the case [`run_in_process`] runs.
pub const RUNNING: &str = "running.txt";

/// How a loader met a case that it met correctly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// It loaded (the binary: rendered).
    Loaded,
    /// It refused with a proper error.
    Refused,
}

/// A loader run in this process: the path of the file loaded and its
/// contents; `Err` holds the error's text.
pub type Loader = fn(&Path, &[u8]) -> Result<(), String>;

/// Checks that an error's text is one non-empty line naming `file`.
pub fn check_error_text(text: &str, file: &str) -> Result<(), String> {
    if text.trim().is_empty() {
        return Err("the error says nothing".to_string());
    }
    if text.contains(['\n', '\r']) {
        return Err(format!("the error spans lines: {text:?}"));
    }
    if !text.contains(file) {
        return Err(format!("the error does not name {file}: {text:?}"));
    }
    Ok(())
}

/// Runs `load` on `case` (written into `ws` first) on a thread of its own
/// with [`LOADER_STACK`], waiting at most `limit`. `Err` says how the
/// loader broke its contract: it panicked, gave no answer in time, or
/// returned an error that is not one line naming the file. A loader that
/// gives no answer keeps running on its thread: the caller should stop.
/// One that aborts the process leaves the case's label in the workspace's
/// [`RUNNING`] file, beside the case's files.
pub fn run_in_process(ws: &Workspace, case: &Case, load: Loader, limit: Duration) -> Result<Outcome, String> {
    ws.write(case);
    // What aborts the process (a failed allocation, a stack overflow) runs no
    // destructor: this file, and the case's own, stay to say what it was
    let running = format!("{}\n{}\n", case.label, case.dir.join(case.main_file()).display());
    let _ = std::fs::write(ws.root.join(RUNNING), running);
    let path = case.path(ws);
    let bytes = case.main_bytes().to_vec();
    let (send, receive) = mpsc::channel();
    let name = format!("fuzz {}", case.label.split(':').next().unwrap_or_default());
    let thread = std::thread::Builder::new()
        .name(name)
        .stack_size(LOADER_STACK)
        .spawn(move || {
            let result = std::panic::catch_unwind(|| load(&path, &bytes));
            let _ = send.send(result);
        })
        .expect("a loader thread must start");
    let verdict = match receive.recv_timeout(limit) {
        Ok(Ok(Ok(()))) => Ok(Outcome::Loaded),
        Ok(Ok(Err(text))) => check_error_text(&text, case.main_file()).map(|()| Outcome::Refused),
        Ok(Err(payload)) => Err(format!("panicked: {}", panic_text(payload.as_ref()))),
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer after {:.0} s", limit.as_secs_f64())),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err("the loader's thread ended without an answer".to_string()),
    };
    if !matches!(&verdict, Err(e) if e.starts_with("no answer")) {
        let _ = thread.join();
    }
    ws.remove(case);
    verdict
}

/// The message of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a payload that is not text)".to_string())
}

/// Runs `exe` ([`RENDER_FLAGS`], `-o out/out.png`, the case's file) on
/// `case` (written into `ws` first) in the workspace's `out/` folder,
/// killing it after `limit`. `Err` says how it broke the CLI's contract:
/// no exit in time, a status other than 0 (rendered) or 2 (refused), an
/// error that is not one `error: ` line at the end of stderr after any
/// warnings, or files in `out/` other than the image after success, or any
/// file at all after an error.
pub fn run_binary(ws: &Workspace, case: &Case, exe: &Path, limit: Duration) -> Result<Outcome, String> {
    ws.write(case);
    let out = ws.root.join("out");
    let (stdout, stderr) = (ws.root.join("stdout.txt"), ws.root.join("stderr.txt"));
    let started = Command::new(exe)
        .args(RENDER_FLAGS)
        .arg("-o")
        .arg(out.join("out.png"))
        .arg(case.path(ws))
        .current_dir(&out)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout).expect("a stdout file"))
        .stderr(std::fs::File::create(&stderr).expect("a stderr file"))
        .spawn();
    let mut child = match started {
        Ok(child) => child,
        Err(e) => panic!("cannot run {}: {e}", exe.display()),
    };
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waiting on the child") {
            break Some(status);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let text = String::from_utf8_lossy(&std::fs::read(&stderr).unwrap_or_default()).into_owned();
    let mut left: Vec<String> = std::fs::read_dir(&out)
        .map(|dir| dir.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    left.sort();
    let verdict = match status.map(|s| (s, s.code())) {
        None => Err(format!("no exit after {:.0} s", limit.as_secs_f64())),
        Some((_, Some(0))) if left == ["out.png"] => Ok(Outcome::Loaded),
        Some((_, Some(0))) => Err(format!("exit 0, but out/ holds {left:?}")),
        Some((_, Some(2))) => check_stderr(&text, case.main_file()).and_then(|()| {
            if left.is_empty() {
                Ok(Outcome::Refused)
            } else {
                Err(format!("exit 2, but out/ holds {left:?}: {}", text.trim_end()))
            }
        }),
        Some((_, Some(code))) => Err(format!("exit {code}: {}", text.trim_end())),
        Some((status, None)) => Err(format!("{status}: {}", text.trim_end())),
    };
    for name in &left {
        let _ = std::fs::remove_file(out.join(name));
    }
    ws.remove(case);
    verdict
}

/// Checks the stderr of a refused run: warnings, then one `error: ` line
/// naming `file` (or the scene built around it) at the end.
fn check_stderr(text: &str, file: &str) -> Result<(), String> {
    let lines: Vec<&str> = text.lines().collect();
    let Some((last, before)) = lines.split_last() else {
        return Err("exit 2 with nothing on stderr".to_string());
    };
    if !last.starts_with("error: ") {
        return Err(format!("stderr does not end with an `error: ` line: {text:?}"));
    }
    // Warnings, and the note of dropped degenerate triangles, may come first
    let stray: Vec<&&str> =
        before.iter().filter(|l| !l.starts_with("warning: ") && !l.contains(" degenerate triangles of ")).collect();
    if !stray.is_empty() {
        return Err(format!("stderr has lines that are neither warnings nor the error: {text:?}"));
    }
    check_error_text(last, file)
}

/// The outcomes of a run of cases, and its failures.
#[derive(Debug, Default)]
pub struct Tally {
    /// Cases run.
    pub cases: usize,
    /// Cases loaded (or rendered).
    pub loaded: usize,
    /// Cases refused with a proper error.
    pub refused: usize,
    /// Each failing case and how it failed.
    pub failures: Vec<(Case, String)>,
    /// The slowest case: its seconds and label.
    pub slowest: (f64, String),
}

impl Tally {
    /// Counts the verdict on `case`, which took `seconds`.
    pub fn add(&mut self, case: &Case, verdict: Result<Outcome, String>, seconds: f64) {
        self.cases += 1;
        match verdict {
            Ok(Outcome::Loaded) => self.loaded += 1,
            Ok(Outcome::Refused) => self.refused += 1,
            Err(e) => self.failures.push((case.clone(), e)),
        }
        if seconds > self.slowest.0 {
            self.slowest = (seconds, case.label.clone());
        }
    }

    /// The failures, one `label: how` line each.
    pub fn failure_lines(&self) -> String {
        self.failures.iter().map(|(case, e)| format!("{}: {e}\n", case.label)).collect()
    }
}

impl fmt::Display for Tally {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} cases: {} ok, {} error, {} failed; slowest {:.3} s",
            self.cases,
            self.loaded,
            self.refused,
            self.failures.len(),
            self.slowest.0
        )?;
        let label: String = self.slowest.1.chars().take(160).collect();
        if !label.is_empty() {
            write!(f, " ({label})")?;
        }
        Ok(())
    }
}

/// A value tree the mutators walk into: a TOML or a JSON value.
trait Tree: Sized {
    /// How many children it has (a table's values, an array's items).
    fn children(&self) -> usize;

    /// Child `i` and the step to it (`.key` or `[i]`).
    fn child(&mut self, i: usize) -> Option<(String, &mut Self)>;
}

/// Follows a random path from `root` down to a value below it that `want`
/// accepts, stopping early at each accepted one with probability 0.35;
/// several tries. Applies `change` there and returns the path, or
/// `None` when no try found one.
fn replace<T: Tree>(rng: &mut Rng, root: &mut T, want: fn(&T) -> bool, change: impl FnOnce(&mut T)) -> Option<String> {
    for _ in 0..24 {
        let mut path = String::new();
        if let Some(v) = walk(root, rng, want, &mut path, true) {
            change(v);
            return Some(path);
        }
    }
    None
}

/// One random path of [`replace`].
fn walk<'a, T: Tree>(
    v: &'a mut T,
    rng: &mut Rng,
    want: fn(&T) -> bool,
    path: &mut String,
    root: bool,
) -> Option<&'a mut T> {
    let n = v.children();
    if !root && want(v) && (n == 0 || rng.chance(0.35)) {
        return Some(v);
    }
    if n == 0 {
        return None;
    }
    let (step, child) = v.child(rng.below(n))?;
    path.push_str(&step);
    walk(child, rng, want, path, false)
}

/// One of `items`, uniformly.
fn pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    &items[rng.below(items.len())]
}

/// Up to `n` characters of `text`, for labels.
fn clip(text: &str, n: usize) -> String {
    let mut out: String = text.chars().take(n).collect();
    if text.chars().nth(n).is_some() {
        out.push_str("...");
    }
    out.escape_debug().to_string()
}

/// Mutates raw bytes: a deleted, inserted, replaced or repeated stretch,
/// or a truncation, one to three times. Describes the changes.
fn mutate_bytes(rng: &mut Rng, bytes: &mut Vec<u8>) -> String {
    const INSERTS: &[&str] = &[
        "[",
        "]",
        "[[",
        "]]",
        "{",
        "}",
        "=",
        "\"",
        "'",
        "\"\"\"",
        "'''",
        "\n",
        "#",
        ",",
        ".",
        "\\",
        "\\u",
        "\0",
        "\u{feff}",
        "\r",
        "\t",
        " = ",
        "é",
        "\u{1F600}",
        "\u{202e}",
        "-",
        "+",
        "e",
        "_",
        "nan",
        "inf",
        "\n[[object]]\n",
        "\n[camera]\n",
        "\ntype = \"sphere\"\n",
    ];
    let mut changes = Vec::new();
    for _ in 0..1 + rng.below(3) {
        let len = bytes.len();
        let at = rng.below(len + 1);
        match rng.below(6) {
            0 if len > 0 => {
                let n = (1 + rng.below(8)).min(len - at.min(len));
                bytes.drain(at..at + n);
                changes.push(format!("deleted {n} bytes at {at}"));
            }
            1 => {
                let insert = pick(rng, INSERTS);
                bytes.splice(at..at, insert.bytes());
                changes.push(format!("inserted {insert:?} at {at}"));
            }
            2 if at < len => {
                let value = u8::try_from(rng.below(256)).unwrap_or(0);
                bytes[at] = value;
                changes.push(format!("byte {at} = {value:#04x}"));
            }
            3 => {
                bytes.truncate(at);
                changes.push(format!("truncated to {at} bytes"));
            }
            _ => {
                // Repeat or move a line
                let lines: Vec<usize> = std::iter::once(0)
                    .chain(bytes.iter().enumerate().filter(|(_, &b)| b == b'\n').map(|(i, _)| i + 1))
                    .collect();
                let start = *pick(rng, &lines);
                let end = bytes[start..].iter().position(|&b| b == b'\n').map_or(len, |i| start + i + 1);
                let line = bytes[start..end].to_vec();
                let to = *pick(rng, &lines);
                let count = if rng.chance(0.2) { 2 + rng.below(200) } else { 1 };
                for _ in 0..count {
                    bytes.splice(to..to, line.iter().copied());
                }
                changes.push(format!("line at byte {start} repeated {count} times at {to}"));
            }
        }
    }
    changes.join(", ")
}
