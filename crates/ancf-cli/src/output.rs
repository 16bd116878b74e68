//! Output files that never destroy the user's data.
//!
//! Every output path of a command is prepared before the computation: `-` is standard
//! output; a path that is the same file as an input (or as another output) is refused; an
//! existing FIFO or device is written directly; anything else gets a temporary file beside
//! it, created up front (so an unwritable directory fails at once, not after a long run).
//! The temporaries are renamed over their targets only at the end, all together
//! ([`commit_all`]): after a failure, a panic or Ctrl-C the old files are untouched and no
//! partial file is left.

use std::fs::OpenOptions;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

use anyhow::{bail, Context, Result};

/// `-`: standard input or output in place of a file.
pub fn is_dash(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Temporary files not yet renamed, removed if the process is interrupted.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Distinguishes the temporaries of one process.
static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// On the first temporary file: Ctrl-C and SIGTERM remove the pending temporaries, then end
/// the process as the signal would have.
fn clean_up_on_signals() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                if let Ok(pending) = PENDING.lock() {
                    for p in pending.iter() {
                        let _ = std::fs::remove_file(p);
                    }
                }
                let _ = signal_hook::low_level::emulate_default_handler(sig);
                std::process::exit(128 + sig);
            }
        });
    });
}

/// The identity of an existing file (device and inode), to compare paths that differ in
/// spelling, links or symlinks.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn identity(path: &Path) -> Option<PathBuf> {
    std::fs::canonicalize(path).ok()
}

/// The canonical spelling of a path that need not exist yet (its directory canonicalised).
fn spelling(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
    path.file_name().map_or(dir.clone(), |n| dir.join(n))
}

/// The files a command reads and writes: each output is checked against the inputs and the
/// outputs before it.
pub struct Files {
    inputs: Vec<PathBuf>,
    outputs: Vec<(PathBuf, String)>,
    stdout: Option<String>,
}

impl Files {
    /// A command reading `inputs` (`None` and `-` are skipped).
    pub fn new<'a>(inputs: impl IntoIterator<Item = Option<&'a Path>>) -> Self {
        Files {
            inputs: inputs
                .into_iter()
                .flatten()
                .filter(|p| !is_dash(p))
                .map(Path::to_path_buf)
                .collect(),
            outputs: Vec::new(),
            stdout: None,
        }
    }

    /// Standard output, for `what`; refused if another output already goes there.
    pub fn stdout(&mut self, what: &str) -> Result<Output> {
        if let Some(other) = &self.stdout {
            bail!("{what} and {other} cannot both go to standard output");
        }
        self.stdout = Some(what.to_string());
        Ok(Output::stdout())
    }

    /// `path` (`-` for standard output) prepared for `what` ("pressure CSV", …): refused if
    /// it is an input or another output or cannot be written, before anything is computed.
    pub fn output(&mut self, path: &Path, what: &str) -> Result<Output> {
        if is_dash(path) {
            return self.stdout(what);
        }
        let shown = path.display();
        if let Some(id) = identity(path) {
            if let Some(input) = self.inputs.iter().find(|i| identity(i) == Some(id)) {
                bail!(
                    "{what} {shown} is the input {}: refusing to overwrite it (choose another output file)",
                    input.display()
                );
            }
        }
        let spelt = spelling(path);
        if let Some((_, other)) = self.outputs.iter().find(|(p, _)| *p == spelt) {
            bail!("{what} {shown} is also the {other}: give each output its own file");
        }
        let out = Output::file(path, what)?;
        self.outputs.push((spelt, what.to_string()));
        Ok(out)
    }

    /// [`Files::output`] for `Some(path)`, standard output for `None`.
    pub fn output_or_stdout(&mut self, path: Option<&Path>, what: &str) -> Result<Output> {
        match path {
            Some(p) => self.output(p, what),
            None => self.stdout(what),
        }
    }
}

/// A prepared output: standard output, a special file written directly, or a temporary
/// file renamed over its target by [`Output::commit`] (removed if dropped before).
pub struct Output {
    out: BufWriter<Box<dyn Write + Send>>,
    /// `(temporary, target)` of a file written via a temporary.
    staged: Option<(PathBuf, PathBuf)>,
    /// How errors name it ("cannot write the SVG file a.svg").
    name: String,
}

impl Output {
    fn stdout() -> Self {
        Output {
            out: BufWriter::new(Box::new(io::stdout())),
            staged: None,
            name: "standard output".into(),
        }
    }

    fn file(path: &Path, what: &str) -> Result<Self> {
        let name = format!("the {what} {}", path.display());
        let meta = std::fs::metadata(path).ok();
        if meta.as_ref().is_some_and(std::fs::Metadata::is_dir) {
            bail!("cannot write {name}: it is a directory");
        }
        if meta.as_ref().is_some_and(|m| !m.is_file()) {
            // A FIFO or a device: written directly (there is nothing to replace).
            let f = OpenOptions::new()
                .write(true)
                .open(path)
                .with_context(|| format!("cannot write {name}"))?;
            return Ok(Output {
                out: BufWriter::new(Box::new(f)),
                staged: None,
                name,
            });
        }
        // Replace the file a symlink points to, not the symlink.
        let target = match &meta {
            Some(_) => std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
            None => path.to_path_buf(),
        };
        let dir = target.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = dir.map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        let base = target
            .file_name()
            .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
        let temp = dir.join(format!(
            ".{base}.{}-{}.ancf-tmp",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        clean_up_on_signals();
        let f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(|e| match e.kind() {
                io::ErrorKind::NotFound => anyhow::anyhow!(
                    "cannot write {name}: the directory {} does not exist",
                    dir.display()
                ),
                _ => anyhow::Error::new(e).context(format!(
                    "cannot write {name} (the directory {} is not writable)",
                    dir.display()
                )),
            })?;
        if let Some(m) = &meta {
            // The replacement keeps the old file's permissions.
            let _ = f.set_permissions(m.permissions());
        }
        if let Ok(mut p) = PENDING.lock() {
            p.push(temp.clone());
        }
        Ok(Output {
            out: BufWriter::new(Box::new(f)),
            staged: Some((temp, target)),
            name,
        })
    }

    /// How errors name this output.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Appends `text`.
    pub fn write_str(&mut self, text: &str) -> Result<()> {
        self.out
            .write_all(text.as_bytes())
            .with_context(|| format!("cannot write {}", self.name))
    }

    /// Writes out what is buffered.
    pub fn flush(&mut self) -> Result<()> {
        self.out
            .flush()
            .with_context(|| format!("cannot write {}", self.name))
    }

    /// Flushes and, for a file written via a temporary, renames it over the target.
    pub fn commit(mut self) -> Result<()> {
        self.flush()?;
        if let Some((temp, target)) = self.staged.take() {
            forget(&temp);
            if let Err(e) = std::fs::rename(&temp, &target) {
                let _ = std::fs::remove_file(&temp);
                return Err(anyhow::Error::new(e).context(format!("cannot write {}", self.name)));
            }
        }
        Ok(())
    }
}

/// Removes `temp` from the temporaries to clean up.
fn forget(temp: &Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.retain(|t| t != temp);
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let Some((temp, _)) = self.staged.take() {
            forget(&temp);
            let _ = std::fs::remove_file(&temp);
        }
    }
}

/// Flushes every output first, then renames them: one that cannot be written leaves all the
/// old files untouched.
pub fn commit_all(outputs: impl IntoIterator<Item = Option<Output>>) -> Result<()> {
    let mut outputs: Vec<Output> = outputs.into_iter().flatten().collect();
    for o in &mut outputs {
        o.flush()?;
    }
    outputs.into_iter().try_for_each(Output::commit)
}

/// Whether `e` is a write to a closed standard output (`ancf … | head -1`), which ends the
/// command quietly.
pub fn is_closed_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<io::Error>()
            .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
    })
}

/// Ends the process as a closed pipe would have (SIGPIPE), the usual status of a pipeline
/// stage whose reader went away.
pub fn exit_closed_pipe() -> ! {
    #[cfg(unix)]
    {
        let _ = signal_hook::low_level::emulate_default_handler(signal_hook::consts::SIGPIPE);
    }
    std::process::exit(141)
}
