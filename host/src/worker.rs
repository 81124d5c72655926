//! Filter calls in worker processes, as GIMP runs its plug-ins and browsers
//! their renderers: a plugin that aborts, dereferences null or exhausts its
//! memory takes only its worker down, and the host reports it and goes on.
//!
//! A worker is the same `restyle` executable run as `restyle worker` (same
//! plugin search path, same environment), with an address-space limit
//! (`--max-memory`). It talks over its stdin and stdout in frames — a kind
//! byte, a little-endian u64 length, the payload — so a document travels
//! without a disk round trip: the host sends an apply request (filter,
//! parameters, document) and reads progress and log frames until the
//! result or the error. Workers are kept in a pool and reused; one that
//! died is replaced by a fresh one for the next call.
//!
//! [`crate::registry::Registry::apply`] decides where a call runs, so no
//! front end knows whether it was isolated.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use restyle_sdk::{AuxInput, ColorLayout, CurvesFile, Document, Image, Params, Pixels};
use serde_json::{Value, json};

use crate::services::{Frontend, Services};

/// Where and how filter calls are isolated.
#[derive(Clone, Debug)]
pub struct Isolation {
    /// The `restyle` executable to run as `restyle worker`.
    pub exe: PathBuf,
    /// Each worker's address-space limit, bytes.
    pub max_memory: u64,
}

impl Isolation {
    /// Workers of this very executable (the command line), with a limit.
    pub fn this_executable(max_memory: u64) -> std::io::Result<Self> {
        Ok(Self {
            exe: std::env::current_exe()?,
            max_memory,
        })
    }
}

/// The default memory limit of a worker: half the machine's memory, at
/// least 1 GiB (8 GiB assumed where it cannot be read).
pub fn default_max_memory() -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            m.lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(16 << 30, |kb| kb * 1024);
    (total / 2).max(1 << 30)
}

/// `4G`, `512M`, `2048K` or a byte count.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (num, mult) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let m = match c.to_ascii_uppercase() {
                'K' => 1u64 << 10,
                'M' => 1 << 20,
                'G' => 1 << 30,
                'T' => 1 << 40,
                _ => {
                    return Err(format!(
                        "\"{text}\": expected a size like 4G, 512M or bytes"
                    ));
                }
            };
            (&t[..i], m)
        }
        _ => (t, 1),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("\"{text}\": expected a size like 4G, 512M or bytes"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("\"{text}\": the size must be positive"));
    }
    let bytes = v * mult as f64;
    if bytes < (64u64 << 20) as f64 {
        return Err(format!(
            "\"{text}\": at least 64M is needed to start a worker"
        ));
    }
    Ok(bytes.min(u64::MAX as f64) as u64)
}

// Frame kinds. Host → worker:
const APPLY: u8 = 1;
// Worker → host:
const PROGRESS: u8 = 10;
const LOG: u8 = 11;
const DONE: u8 = 12;
const FAILED: u8 = 13;

/// Largest frame accepted (a document is at most 2 GiB of pixels, the
/// decoding limit, plus its JSON).
const MAX_FRAME: u64 = 5 << 30;

fn write_frame(w: &mut dyn Write, kind: u8, payload: &[u8]) -> std::io::Result<()> {
    w.write_all(&[kind])?;
    w.write_all(&(payload.len() as u64).to_le_bytes())?;
    w.write_all(payload)?;
    w.flush()
}

fn layout_of(name: &str) -> Result<ColorLayout, String> {
    [
        ColorLayout::Gray,
        ColorLayout::GrayAlpha,
        ColorLayout::Rgb,
        ColorLayout::Rgba,
    ]
    .into_iter()
    .find(|l| l.name() == name)
    .ok_or_else(|| format!("unknown layout \"{name}\""))
}

/// An image's header (its samples follow the document's header in order).
fn image_head(img: &Image) -> Value {
    json!({
        "width": img.width(), "height": img.height(),
        "layout": img.layout().name(), "bit_depth": img.bit_depth(),
    })
}

/// The samples as bytes, 16-bit ones little-endian: on a little-endian
/// machine a view of the image's own buffer, so nothing is copied.
fn sample_bytes(img: &Image) -> std::borrow::Cow<'_, [u8]> {
    match img.pixels() {
        Pixels::U8(v) => std::borrow::Cow::Borrowed(v),
        Pixels::U16(v) if cfg!(target_endian = "little") => {
            std::borrow::Cow::Borrowed(bytemuck::cast_slice(v))
        }
        Pixels::U16(v) => std::borrow::Cow::Owned(v.iter().flat_map(|s| s.to_le_bytes()).collect()),
    }
}

/// Write a document as one frame: a u64 header length, the header JSON
/// (`extra` plus the document's curves, meta and image shapes), then every
/// image's samples, straight from their buffers.
fn write_doc(
    w: &mut dyn Write,
    kind: u8,
    mut extra: serde_json::Map<String, Value>,
    doc: &Document,
) -> std::io::Result<()> {
    extra.insert("image".into(), image_head(&doc.image));
    extra.insert("annotations".into(), json!(doc.curves_file().to_json()));
    let mut images = vec![&doc.image];
    let aux: Vec<Value> = doc
        .aux
        .iter()
        .map(|(name, a)| {
            if let Some(i) = &a.image {
                images.push(i);
            }
            json!({
                "name": name,
                "image": a.image.as_ref().map(image_head),
                "curves": CurvesFile { curves: a.curves.clone(), meta: a.meta.clone(), ..Default::default() }.to_json(),
            })
        })
        .collect();
    extra.insert("aux".into(), Value::Array(aux));
    let head = serde_json::to_vec(&extra).expect("plain JSON");
    let blobs: Vec<_> = images.iter().map(|i| sample_bytes(i)).collect();
    let total = 8 + head.len() + blobs.iter().map(|b| b.len()).sum::<usize>();
    w.write_all(&[kind])?;
    w.write_all(&(total as u64).to_le_bytes())?;
    w.write_all(&(head.len() as u64).to_le_bytes())?;
    w.write_all(&head)?;
    for b in &blobs {
        w.write_all(b)?;
    }
    w.flush()
}

/// Read an image of this header from the stream, straight into its buffer.
fn read_image(r: &mut dyn Read, h: &Value, left: &mut u64) -> Result<Image, String> {
    let n = |k: &str| h[k].as_u64().ok_or_else(|| format!("image header: no {k}"));
    let (w, ht) = (n("width")?, n("height")?);
    let layout = layout_of(h["layout"].as_str().unwrap_or(""))?;
    let count = w
        .checked_mul(ht)
        .and_then(|p| p.checked_mul(layout.channels() as u64))
        .ok_or("image too large")?;
    let wide = n("bit_depth")? > 8;
    let bytes = if wide { count * 2 } else { count };
    if bytes > *left {
        return Err("image bytes beyond the frame".into());
    }
    *left -= bytes;
    let io = |e: std::io::Error| e.to_string();
    let pixels = if wide {
        let mut v = vec![0u16; count as usize];
        r.read_exact(bytemuck::cast_slice_mut(&mut v)).map_err(io)?;
        if cfg!(target_endian = "big") {
            v.iter_mut().for_each(|s| *s = u16::from_le(*s));
        }
        Pixels::U16(v)
    } else {
        let mut v = vec![0u8; count as usize];
        r.read_exact(&mut v).map_err(io)?;
        Pixels::U8(v)
    };
    Image::new(w as u32, ht as u32, layout, pixels).map_err(|e| e.to_string())
}

/// Read a document frame's body of `len` bytes: the header and the
/// document.
fn read_doc(r: &mut dyn Read, len: u64) -> Result<(Value, Document), String> {
    let io = |e: std::io::Error| e.to_string();
    let mut n = [0u8; 8];
    r.read_exact(&mut n).map_err(io)?;
    let head_len = u64::from_le_bytes(n);
    if head_len > len.saturating_sub(8) || head_len > MAX_HEADER {
        return Err("header longer than the frame".into());
    }
    let mut head = vec![0u8; head_len as usize];
    r.read_exact(&mut head).map_err(io)?;
    let mut left = len - 8 - head_len;
    let header: Value = serde_json::from_slice(&head).map_err(|e| e.to_string())?;
    let image = read_image(r, &header["image"], &mut left)?;
    let ann = CurvesFile::from_json(header["annotations"].as_str().unwrap_or("{}"))?;
    let mut doc = Document::new(image).with_curves_file(ann);
    for a in header["aux"].as_array().into_iter().flatten() {
        let image = match &a["image"] {
            Value::Null => None,
            h => Some(read_image(r, h, &mut left)?),
        };
        let file = CurvesFile::from_json(a["curves"].as_str().unwrap_or("{}"))?;
        doc.aux.push((
            a["name"].as_str().unwrap_or_default().to_owned(),
            AuxInput {
                image,
                curves: file.curves,
                meta: file.meta,
            },
        ));
    }
    if left != 0 {
        return Err("trailing bytes in the frame".into());
    }
    Ok((header, doc))
}

/// Largest document header (curves and meta as JSON).
const MAX_HEADER: u64 = 256 << 20;

/// A frame as the reading side sees it: a document decoded on the way in,
/// or a small payload.
enum Frame {
    Doc(u8, Box<Result<(Value, Document), String>>),
    Small(u8, Vec<u8>),
}

/// Read the next frame; documents (`APPLY`, `DONE`) are decoded from the
/// stream into their buffers. `None` at the end of the stream.
fn next_frame(r: &mut dyn Read) -> std::io::Result<Option<Frame>> {
    let mut head = [0u8; 9];
    match r.read_exact(&mut head) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) => return Err(e),
    }
    let (kind, len) = (
        head[0],
        u64::from_le_bytes(head[1..].try_into().expect("8 bytes")),
    );
    if len > MAX_FRAME {
        return Err(std::io::Error::other(format!("frame of {len} bytes")));
    }
    if kind == APPLY || kind == DONE {
        return Ok(Some(Frame::Doc(kind, Box::new(read_doc(r, len)))));
    }
    let mut payload = vec![0u8; len as usize];
    r.read_exact(&mut payload)?;
    Ok(Some(Frame::Small(kind, payload)))
}

/// What a call in a worker came to.
pub enum Outcome {
    /// The filter's result.
    Done(Box<Document>),
    /// The filter (or the worker's host) returned this error.
    Failed(String),
    /// The worker died: how, in words (the signal or exit status).
    Died(String),
    /// The user asked to stop; the worker was stopped.
    Cancelled,
}

/// One running worker.
struct Worker {
    child: Child,
    stdin: BufWriter<ChildStdin>,
    frames: Receiver<Option<Frame>>,
}

impl Worker {
    fn start(iso: &Isolation) -> std::io::Result<Self> {
        let mut cmd = Command::new(&iso.exe);
        cmd.env("RESTYLE_HOST_PID", std::process::id().to_string());
        let mut child = cmd
            .arg("worker")
            .arg("--max-memory")
            .arg(iso.max_memory.to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()?;
        let (stdin, stdout) = (
            child.stdin.take().expect("piped"),
            child.stdout.take().expect("piped"),
        );
        // Documents are megabytes: a 1 MiB pipe (Linux's default ceiling)
        // moves one in a few writes instead of fifty 64 KiB ones.
        #[cfg(target_os = "linux")]
        {
            let _ = rustix::pipe::fcntl_setpipe_size(&stdin, 1 << 20);
            let _ = rustix::pipe::fcntl_setpipe_size(&stdout, 1 << 20);
        }
        let stdin = BufWriter::new(stdin);
        let mut stdout = BufReader::new(stdout);
        let (tx, frames) = channel();
        std::thread::spawn(move || {
            loop {
                match next_frame(&mut stdout) {
                    Ok(Some(f)) => {
                        if tx.send(Some(f)).is_err() {
                            return;
                        }
                    }
                    _ => {
                        let _ = tx.send(None);
                        return;
                    }
                }
            }
        });
        Ok(Self {
            child,
            stdin,
            frames,
        })
    }

    /// How the worker ended (it has closed its output).
    fn death(&mut self) -> String {
        let status = match self.child.wait() {
            Ok(s) => s,
            Err(e) => return format!("could not be waited for: {e}"),
        };
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            if let Some(sig) = status.signal() {
                return format!("was killed by signal {sig} ({})", signal_name(sig));
            }
        }
        match status.code() {
            Some(c) => format!("exited with status {c}"),
            None => "ended".into(),
        }
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.kill();
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        4 => "SIGILL",
        6 => "SIGABRT: an abort, or an allocation the memory limit refused",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV: an invalid memory access",
        15 => "SIGTERM",
        _ => "a signal",
    }
}

/// Workers kept for reuse.
#[derive(Default)]
pub struct Pool {
    idle: Mutex<Vec<Worker>>,
}

impl Pool {
    /// Run `filter` on `doc` in a worker, forwarding its progress and log
    /// lines to `services`; a cancel request stops (kills) the worker.
    pub fn apply(
        &self,
        iso: &Isolation,
        filter: &str,
        doc: &Document,
        params: &Params,
        services: &Services,
    ) -> Outcome {
        let worker = self.idle.lock().ok().and_then(|mut v| v.pop());
        let mut worker = match worker.map_or_else(|| Worker::start(iso), Ok) {
            Ok(w) => w,
            Err(e) => {
                return Outcome::Died(format!("could not be started ({}: {e})", iso.exe.display()));
            }
        };
        let mut header = serde_json::Map::new();
        header.insert("filter".into(), json!(filter));
        header.insert("params".into(), serde_json::to_value(params).expect("json"));
        if write_doc(&mut worker.stdin, APPLY, header, doc).is_err() {
            // It died before or while reading: say how.
            let how = worker.death();
            return Outcome::Died(how);
        }
        loop {
            let frame = match worker.frames.recv_timeout(Duration::from_millis(50)) {
                Ok(f) => f,
                Err(RecvTimeoutError::Timeout) => {
                    if services.is_cancelled() {
                        worker.kill();
                        return Outcome::Cancelled;
                    }
                    continue;
                }
                Err(RecvTimeoutError::Disconnected) => None,
            };
            let Some(frame) = frame else {
                let how = worker.death();
                return if services.is_cancelled() {
                    Outcome::Cancelled
                } else {
                    Outcome::Died(how)
                };
            };
            match frame {
                Frame::Small(PROGRESS, payload) => {
                    if let Ok(v) = serde_json::from_slice::<Value>(&payload) {
                        let f = v["fraction"].as_f64().unwrap_or(0.0) as f32;
                        services.progress(f, v["message"].as_str().unwrap_or(""));
                    }
                }
                Frame::Small(LOG, payload) => {
                    if let Ok(v) = serde_json::from_slice::<Value>(&payload) {
                        let level = v["level"].as_u64().unwrap_or(2) as u8;
                        services.print(level, v["message"].as_str().unwrap_or(""));
                    }
                }
                Frame::Doc(DONE, out) => {
                    if let Ok(mut idle) = self.idle.lock() {
                        idle.push(worker);
                    }
                    return match *out {
                        Ok((_, doc)) => Outcome::Done(Box::new(doc)),
                        Err(e) => {
                            Outcome::Failed(format!("its worker sent a broken document: {e}"))
                        }
                    };
                }
                Frame::Small(FAILED, payload) => {
                    if let Ok(mut idle) = self.idle.lock() {
                        idle.push(worker);
                    }
                    return Outcome::Failed(String::from_utf8_lossy(&payload).into_owned());
                }
                _ => {}
            }
        }
    }
}

/// Where the worker writes its frames.
type Out = Arc<Mutex<BufWriter<Box<dyn Write + Send>>>>;

/// The worker's stdout as a plain file: `Stdout` is line-buffered, and a
/// document's pixels are full of newline bytes (a write per newline made a
/// 3 MB document cost 20 ms).
fn raw_stdout() -> Box<dyn Write + Send> {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        if let Ok(fd) = std::io::stdout().as_fd().try_clone_to_owned() {
            return Box::new(std::fs::File::from(fd));
        }
    }
    Box::new(std::io::stdout())
}

/// The worker side's frontend: progress and log lines become frames.
struct Relay {
    out: Out,
    cancel: Arc<std::sync::atomic::AtomicBool>,
}

impl Frontend for Relay {
    fn progress(&self, _: &str, fraction: f32, message: &str) {
        let v = json!({"fraction": fraction, "message": message}).to_string();
        if let Ok(mut o) = self.out.lock() {
            let _ = write_frame(&mut *o, PROGRESS, v.as_bytes());
        }
    }

    fn log(&self, _: &str, level: u8, message: &str) {
        let v = json!({"level": level, "message": message}).to_string();
        if let Ok(mut o) = self.out.lock() {
            let _ = write_frame(&mut *o, LOG, v.as_bytes());
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// `restyle worker`: set the memory limit, load the plugins, then answer
/// apply requests on stdin until it closes. Returns the exit status.
pub fn serve(max_memory: u64, cancel: Arc<std::sync::atomic::AtomicBool>) -> i32 {
    #[cfg(unix)]
    {
        if let Err(e) = rlimit::setrlimit(rlimit::Resource::AS, max_memory, max_memory) {
            eprintln!("restyle worker: cannot set the memory limit: {e}");
        }
        // A crashing plugin must not leave multi-gigabyte core files in
        // the user's folder.
        let _ = rlimit::setrlimit(rlimit::Resource::CORE, 0, 0);
    }
    // A host killed outright (SIGKILL) takes its workers with it, even in
    // the middle of a long filter: a watcher notices the host is gone (the
    // worker was re-parented). Not PR_SET_PDEATHSIG: that fires when the
    // host *thread* that started the worker ends, and workers outlive the
    // window's job threads.
    #[cfg(unix)]
    if let Some(host) = std::env::var("RESTYLE_HOST_PID")
        .ok()
        .and_then(|p| p.parse::<u32>().ok())
    {
        std::thread::spawn(move || {
            loop {
                if std::os::unix::process::parent_id() != host {
                    std::process::exit(1);
                }
                std::thread::sleep(Duration::from_millis(250));
            }
        });
    }
    let registry = crate::registry::Registry::discover();
    let out: Out = Arc::new(Mutex::new(BufWriter::with_capacity(1 << 20, raw_stdout())));
    let mut input = BufReader::new(std::io::stdin());
    let frontend: Arc<dyn Frontend> = Arc::new(Relay {
        out: out.clone(),
        cancel,
    });
    loop {
        let request = match next_frame(&mut input) {
            Ok(Some(Frame::Doc(APPLY, r))) => *r,
            Ok(Some(_)) => continue,
            _ => return 0,
        };
        let reply = match request {
            Err(e) => Err(format!("a broken request: {e}")),
            Ok((header, doc)) => {
                let filter = header["filter"].as_str().unwrap_or_default().to_owned();
                let params: Params =
                    serde_json::from_value(header["params"].clone()).unwrap_or_default();
                let services = Services::new(filter.clone(), frontend.clone());
                registry
                    .apply_here(&filter, doc, &params, &services)
                    .map_err(|e| match e {
                        // The host adds which filter and plugin.
                        crate::Error::Filter { message, .. } => message,
                        other => other.to_string(),
                    })
            }
        };
        let Ok(mut o) = out.lock() else { return 1 };
        let sent = match reply {
            Ok(doc) => write_doc(&mut *o, DONE, serde_json::Map::new(), &doc),
            Err(e) => write_frame(&mut *o, FAILED, e.as_bytes()),
        };
        if sent.is_err() {
            return 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documents_cross_the_pipe_unchanged() {
        let img = Image::new(
            2,
            1,
            ColorLayout::GrayAlpha,
            Pixels::U16(vec![1, 65535, 300, 7]),
        )
        .unwrap();
        let json =
            r#"{"curves":[{"id":"a","source":[[0,0],[1,1],[2,2],[3,3]]}],"meta":{"k":1},"x":true}"#;
        let mut doc = Document::new(img).with_curves_file(CurvesFile::from_json(json).unwrap());
        doc.aux.push((
            "sketch".into(),
            AuxInput {
                image: Some(Image::blank(3, 2, ColorLayout::Rgb, 8)),
                curves: vec![],
                meta: Default::default(),
            },
        ));
        let mut h = serde_json::Map::new();
        h.insert("filter".into(), json!("f"));
        let mut wire = Vec::new();
        write_doc(&mut wire, APPLY, h, &doc).unwrap();
        let Some(Frame::Doc(APPLY, read)) = next_frame(&mut wire.as_slice()).unwrap() else {
            panic!("a document frame")
        };
        let (head, back) = read.unwrap();
        assert_eq!(head["filter"], "f");
        assert_eq!(back, doc);
    }

    #[test]
    fn sizes_parse_and_tiny_ones_are_refused() {
        assert_eq!(parse_size("4G").unwrap(), 4 << 30);
        assert_eq!(parse_size("512m").unwrap(), 512 << 20);
        assert_eq!(parse_size("1.5G").unwrap(), 3 << 29);
        assert!(parse_size("10").is_err());
        assert!(parse_size("lots").is_err());
        assert!(default_max_memory() >= 1 << 30);
    }
}
