//! The re-run worker: one thread that owns the [`Simulation`] and runs it again on every change.
//!
//! Why a thread of its own: a run is CPU work of a few milliseconds to a second, and the async
//! executor must keep answering the page meanwhile. Requests are coalesced, not queued: slider
//! values are kept per parameter (the latest value wins) and a file change is one flag with a
//! debounce deadline, so a slider dragged faster than the diagram runs costs one run per
//! finished run, never a backlog.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use blocksim_engine::linear::freq;
use blocksim_engine::linear::InputPoint;
use blocksim_engine::{FileSystem, Registry, Simulation};
use notify::{RecursiveMode, Watcher};
use serde_json::{json, Map, Value};
use tokio::sync::watch;

use crate::{GraphFn, ViewOptions};

/// How long a file must stay quiet after a change before it is read again: editors write a
/// file in several steps (truncate, write, rename), and reading between them gives a
/// spurious error.
pub(crate) const DEBOUNCE: Duration = Duration::from_millis(120);

/// What the page and the file watcher asked for since the worker last looked.
#[derive(Default)]
struct Pending {
    /// Read the file again at this instant (the last file event plus [`DEBOUNCE`]).
    reload_at: Option<Instant>,
    /// Parameter values from the sliders, latest per name.
    params: Vec<(String, f64)>,
    /// The id of the latest slider request, echoed in the result (the page times itself).
    request: Option<u64>,
    /// Drop every slider value and run the file as written.
    reset: bool,
    stop: bool,
}

/// The worker's mailbox, shared with the server and the file watcher.
#[derive(Default)]
pub(crate) struct Requests {
    pending: Mutex<Pending>,
    wake: Condvar,
    /// The diagram's files, absolute: the watcher's events name paths, these are ours.
    watched: Mutex<HashSet<PathBuf>>,
}

impl Requests {
    /// A slider moved: `name` is now `value` (an earlier value of it not yet run is dropped).
    pub(crate) fn set(&self, name: &str, value: f64, request: Option<u64>) {
        let mut p = self.lock();
        match p.params.iter_mut().find(|(n, _)| n == name) {
            Some(entry) => entry.1 = value,
            None => p.params.push((name.to_string(), value)),
        }
        if request.is_some() {
            p.request = request;
        }
        self.wake.notify_one();
    }

    /// Back to the file's own values.
    pub(crate) fn reset(&self) {
        let mut p = self.lock();
        p.reset = true;
        p.params.clear();
        self.wake.notify_one();
    }

    /// A watched file changed: read it again once it has been quiet for [`DEBOUNCE`].
    pub(crate) fn file_changed(&self) {
        let mut p = self.lock();
        p.reload_at = Some(Instant::now() + DEBOUNCE);
        self.wake.notify_one();
    }

    pub(crate) fn stop(&self) {
        self.lock().stop = true;
        self.wake.notify_one();
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Pending> {
        // A panic elsewhere while holding the lock leaves plain data behind: keep using it.
        self.pending.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Wait for work; `None` when asked to stop.
    fn next(&self) -> Option<Job> {
        let mut p = self.lock();
        loop {
            if p.stop {
                return None;
            }
            let now = Instant::now();
            let reload = p.reload_at.is_some_and(|at| at <= now);
            if reload || !p.params.is_empty() || p.reset {
                if reload {
                    p.reload_at = None;
                }
                return Some(Job {
                    reload,
                    reset: std::mem::take(&mut p.reset),
                    params: std::mem::take(&mut p.params),
                    request: p.request.take(),
                });
            }
            p = match p.reload_at {
                Some(at) => {
                    self.wake
                        .wait_timeout(p, at.saturating_duration_since(now))
                        .unwrap_or_else(|e| e.into_inner())
                        .0
                }
                None => self.wake.wait(p).unwrap_or_else(|e| e.into_inner()),
            };
        }
    }
}

struct Job {
    reload: bool,
    reset: bool,
    params: Vec<(String, f64)>,
    request: Option<u64>,
}

/// The worker's state between runs.
pub(crate) struct Worker {
    pub(crate) file: PathBuf,
    pub(crate) registry: Registry,
    pub(crate) source: FileSystem,
    pub(crate) graph: GraphFn,
    pub(crate) options: ViewOptions,
    pub(crate) requests: Arc<Requests>,
    pub(crate) results: watch::Sender<Arc<String>>,
    /// The last simulation that compiled (kept while the file is broken).
    sim: Option<Simulation>,
    /// Slider values applied to `sim`.
    overrides: Vec<(String, f64)>,
    /// The directories the watcher watches.
    watched_dirs: HashSet<PathBuf>,
}

impl Worker {
    pub(crate) fn new(
        file: PathBuf,
        registry: Registry,
        source: FileSystem,
        graph: GraphFn,
        options: ViewOptions,
        requests: Arc<Requests>,
        results: watch::Sender<Arc<String>>,
    ) -> Worker {
        Worker {
            file,
            registry,
            source,
            graph,
            options,
            requests,
            results,
            sim: None,
            overrides: Vec::new(),
            watched_dirs: HashSet::new(),
        }
    }

    /// Run until [`Requests::stop`]. The first run happens at once.
    pub(crate) fn serve(mut self) {
        let requests = Arc::clone(&self.requests);
        let watcher_requests = Arc::clone(&requests);
        // The watcher calls back on its own thread; a failure to watch is reported on the page
        // (the view still works, without following saves).
        let mut watcher =
            notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
                if let Ok(event) = event {
                    if !matches!(event.kind, notify::EventKind::Access(_)) {
                        watcher_requests.file_changed_paths(&event.paths);
                    }
                }
            });
        self.reload(None);
        self.watch(watcher.as_mut().ok());
        if let Err(e) = &watcher {
            self.send_error(&format!(
                "cannot watch the diagram's files for changes ({e}): saves are not followed; restart `blocksim view` after editing"
            ));
        }
        while let Some(job) = requests.next() {
            if job.reload {
                self.reload(job.request);
                self.watch(watcher.as_mut().ok());
                continue;
            }
            if job.reset {
                self.overrides.clear();
                if self.sim.is_some() {
                    self.reload(job.request);
                    continue;
                }
            }
            let Some(sim) = self.sim.as_mut() else {
                continue;
            };
            let mut failed = None;
            for (name, value) in &job.params {
                match sim.set_parameter(name, *value) {
                    Ok(()) => match self.overrides.iter_mut().find(|(n, _)| n == name) {
                        Some(entry) => entry.1 = *value,
                        None => self.overrides.push((name.clone(), *value)),
                    },
                    Err(e) => failed = Some(format!("{name} = {value}: {e}")),
                }
            }
            if let Some(message) = failed {
                self.send_error(&message);
                continue;
            }
            self.run_and_send(job.request, false);
        }
    }

    /// Watch the directories of the diagram's files (editors replace a file by renaming a new
    /// one over it, which a watch on the file itself would lose).
    fn watch(&mut self, watcher: Option<&mut notify::RecommendedWatcher>) {
        let Some(watcher) = watcher else {
            return;
        };
        // The top file always, even while it does not compile; its subsystem files as of the
        // last good compile.
        let mut files: HashSet<PathBuf> = HashSet::from([absolute(&self.file)]);
        if let Some(sim) = self.sim.as_ref() {
            files.extend(sim.files().iter().map(|f| absolute(f)));
        }
        let dirs: HashSet<PathBuf> = files
            .iter()
            .filter_map(|f| f.parent().map(Path::to_path_buf))
            .collect();
        for dir in self.watched_dirs.difference(&dirs) {
            let _ = watcher.unwatch(dir);
        }
        for dir in dirs.difference(&self.watched_dirs) {
            if let Err(e) = watcher.watch(dir, RecursiveMode::NonRecursive) {
                self.send_error(&format!("cannot watch {}: {e}", dir.display()));
            }
        }
        self.watched_dirs = dirs;
        self.requests.set_watched(files);
    }

    /// Compile the file again; on success the sliders start from the file's values.
    fn reload(&mut self, request: Option<u64>) {
        let source = self.source.clone();
        match Simulation::from_source(source, &self.file, &self.registry) {
            Ok(sim) => {
                self.sim = Some(sim);
                self.overrides.clear();
                self.run_and_send(request, true);
            }
            Err(e) => self.send_error(&e.to_string()),
        }
    }

    fn send_error(&self, message: &str) {
        let text = json!({"type": "error", "message": message}).to_string();
        self.results.send_replace(Arc::new(text));
    }

    /// Run the simulation (and its family, and its frequency responses) and publish the result.
    fn run_and_send(&mut self, request: Option<u64>, reloaded: bool) {
        match self.result(request, reloaded) {
            Ok(text) => {
                self.results.send_replace(Arc::new(text));
            }
            Err(message) => self.send_error(&message),
        }
    }

    fn result(&mut self, request: Option<u64>, reloaded: bool) -> Result<String, String> {
        let started = Instant::now();
        let sim = self.sim.as_mut().ok_or("no diagram compiled yet")?;
        // A re-run on a slider move never talks to hardware: a `tom1a` block serves its model.
        sim.offline();
        sim.run().map_err(|e| e.to_string())?;
        let run_ms = started.elapsed().as_secs_f64() * 1e3;
        let panels = panels(sim);
        let shown: Vec<String> = {
            let mut seen = Vec::new();
            for p in &panels {
                for s in p["signals"].as_array().into_iter().flatten() {
                    let s = s.as_str().unwrap_or_default().to_string();
                    if !seen.contains(&s) {
                        seen.push(s);
                    }
                }
            }
            seen
        };
        let main = columns(sim, &shown)?;
        let stats = sim.stats();
        let stats = json!({
            "accepted_steps": stats.accepted_steps,
            "rejected_steps": stats.rejected_steps,
            "events": stats.events,
            "breakpoints": stats.breakpoints,
            "rhs_evaluations": stats.rhs_evaluations,
            "rows": stats.rows,
            "run_ms": run_ms,
            "recompiles": sim.recompiles(),
        });
        let params = parameters(sim, &self.overrides);
        let mut message = Map::new();
        message.insert("type".into(), "result".into());
        message.insert("request".into(), json!(request));
        message.insert("file".into(), self.file.display().to_string().into());
        message.insert("name".into(), sim.model().name().into());
        message.insert("panels".into(), Value::Array(panels));
        message.insert("run".into(), main);
        message.insert("stats".into(), stats);
        message.insert("params".into(), params);
        message.insert("reloaded".into(), reloaded.into());
        if reloaded {
            message.insert("graph".into(), (self.graph)(sim.model()).into());
        }
        // Bode and loop measures before the family: the family's set_parameter rebuilds blocks.
        message.insert("freq".into(), self.frequency()?);
        message.insert("family".into(), self.family(&shown)?);
        Ok(Value::Object(message).to_string())
    }

    /// One run per `--family` value, the other parameters as the sliders have them; then the
    /// family's parameter is put back.
    fn family(&mut self, shown: &[String]) -> Result<Value, String> {
        let Some((name, values)) = self.options.family.clone() else {
            return Ok(Value::Null);
        };
        let sim = self.sim.as_mut().ok_or("no diagram")?;
        let before = self
            .overrides
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .or_else(|| {
                sim.parameters()
                    .into_iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, v)| v)
            })
            .ok_or_else(|| format!("--family {name}: the diagram has no parameter `{name}`"))?;
        let mut runs = Vec::new();
        for value in values {
            sim.set_parameter(&name, value)
                .map_err(|e| format!("--family {name}={value}: {e}"))?;
            sim.offline();
            sim.run()
                .map_err(|e| format!("--family {name}={value}: {e}"))?;
            let mut run = columns(sim, shown)?;
            run["label"] = format!("{name}={value}").into();
            runs.push(run);
        }
        sim.set_parameter(&name, before)
            .map_err(|e| format!("--family {name}: {e}"))?;
        Ok(Value::Array(runs))
    }

    /// The Bode plot of `--from`/`--to` and the loop measures of `--loop`, at the initial
    /// operating point.
    fn frequency(&mut self) -> Result<Value, String> {
        let (bode, loop_at) = (self.options.bode.clone(), self.options.loop_at.clone());
        if bode.is_none() && loop_at.is_none() {
            return Ok(Value::Null);
        }
        let sim = self.sim.as_mut().ok_or("no diagram")?;
        let lin = sim.linearize(None).map_err(|e| e.to_string())?;
        let omega = &self.options.omegas;
        let mut out = Map::new();
        out.insert("omega".into(), json!(omega));
        if let Some((from, to)) = &bode {
            let sys = lin
                .system(&[InputPoint::additive(from)], std::slice::from_ref(to))
                .map_err(|e| e.to_string())?;
            let resp = freq::response(&sys, omega).map_err(|e| e.to_string())?;
            out.insert(
                "bode".into(),
                json!({"from": from, "to": to, "mag_db": finite(resp.mag_db(0)), "phase_deg": finite(resp.phase_deg(0))}),
            );
        }
        if let Some(name) = &loop_at {
            let ls = freq::loop_transfer(&lin, name).map_err(|e| e.to_string())?;
            let m = freq::loop_measures(|w| ls.eval(w), omega).map_err(|e| e.to_string())?;
            let l: Vec<_> = omega
                .iter()
                .map(|&w| ls.eval(w))
                .collect::<Result<_, _>>()
                .map_err(|e| e.to_string())?;
            let crossing = |c: &Option<freq::Crossing>| match c {
                Some(c) => json!({"margin": c.margin, "omega": c.omega}),
                None => Value::Null,
            };
            out.insert(
                "loop".into(),
                json!({
                    "at": name,
                    "mag_db": finite(l.iter().map(|v| freq::mag_db(*v)).collect()),
                    "phase_deg": finite(freq::unwrapped_phase_deg(&l)),
                    "phase_margin": crossing(&m.phase_margin),
                    "gain_margin": crossing(&m.gain_margin),
                    "ms": {"value": m.ms.value, "omega": m.ms.omega},
                    "mt": {"value": m.mt.value, "omega": m.mt.omega},
                }),
            );
        }
        Ok(Value::Object(out))
    }
}

impl Requests {
    /// The watcher's paths: a change of a watched file (or its directory's listing naming it).
    fn file_changed_paths(&self, paths: &[PathBuf]) {
        let hit = {
            let watched = self.watched.lock().unwrap_or_else(|e| e.into_inner());
            paths.iter().any(|p| watched.contains(&absolute(p)))
        };
        if hit {
            self.file_changed();
        }
    }

    fn set_watched(&self, files: HashSet<PathBuf>) {
        *self.watched.lock().unwrap_or_else(|e| e.into_inner()) = files;
    }
}

/// A path made absolute without resolving symlinks of the file itself (the watcher reports the
/// path as it was watched).
fn absolute(path: &Path) -> PathBuf {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir
        .map(|d| d.canonicalize().unwrap_or_else(|_| d.to_path_buf()))
        .or_else(|| {
            std::env::current_dir()
                .ok()
                .and_then(|d| d.canonicalize().ok())
        })
        .unwrap_or_default();
    match path.file_name() {
        Some(name) => dir.join(name),
        None => dir,
    }
}

/// JSON cannot carry NaN or infinities: they become null (a gap in the curve).
fn finite(values: Vec<f64>) -> Value {
    Value::Array(
        values
            .into_iter()
            .map(|v| if v.is_finite() { json!(v) } else { Value::Null })
            .collect(),
    )
}

/// `{t: [...], columns: {name: [...]}}` of the last run, every row (the cursor reads them all).
fn columns(sim: &Simulation, names: &[String]) -> Result<Value, String> {
    let recording = sim.recording();
    let mut cols = Map::new();
    for name in names {
        let col = recording.column(name).ok_or_else(|| {
            format!(
                "plot signal `{name}` is not recorded; recorded: {}",
                recording.names.join(", ")
            )
        })?;
        cols.insert(name.clone(), finite(col.to_vec()));
    }
    Ok(json!({"t": finite(recording.t.clone()), "columns": cols}))
}

/// The `plot:` panels (one panel with every recorded signal without a `plot:` section).
fn panels(sim: &Simulation) -> Vec<Value> {
    match sim.plot() {
        Some(plot) => plot
            .panels
            .iter()
            .map(|p| {
                json!({
                    "title": p.title,
                    "signals": p.signals,
                    "ylabel": p.ylabel,
                    "ylim": p.ylim,
                    "labels": p.labels,
                })
            })
            .collect(),
        None => vec![json!({
            "title": Value::Null,
            "signals": sim.recording().names,
            "ylabel": Value::Null,
            "ylim": Value::Null,
            "labels": {},
        })],
    }
}

/// The sliders: every top-level parameter, its value now, and its range (the file's `range:`
/// or a span around the value).
fn parameters(sim: &Simulation, overrides: &[(String, f64)]) -> Value {
    let declared = sim.declared_ranges();
    Value::Array(
        sim.parameters()
            .into_iter()
            .map(|(name, value)| {
                let (lo, hi) = declared
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, [lo, hi])| (*lo, *hi))
                    .unwrap_or_else(|| around(value));
                let set = overrides.iter().any(|(n, _)| *n == name);
                json!({"name": name, "value": value, "lo": lo, "hi": hi, "set": set})
            })
            .collect(),
    )
}

/// A slider's span when the file declares none: from zero to twice the value (mirrored for a
/// negative one), so the value sits in the middle; [-1, 1] around zero.
pub(crate) fn around(value: f64) -> (f64, f64) {
    if value > 0.0 {
        (0.0, 2.0 * value)
    } else if value < 0.0 {
        (2.0 * value, 0.0)
    } else {
        (-1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slider_values_are_coalesced_and_the_latest_wins() {
        let requests = Requests::default();
        requests.set("Kp", 0.1, Some(1));
        requests.set("Kd", 2.0, Some(2));
        requests.set("Kp", 0.3, Some(3));
        let job = requests.next().expect("work is pending");
        // One run for three moves: Kp at its last value, Kd kept, the last request's id.
        assert_eq!(
            job.params,
            vec![("Kp".to_string(), 0.3), ("Kd".to_string(), 2.0)]
        );
        assert_eq!(job.request, Some(3));
        assert!(!job.reload && !job.reset);
        requests.stop();
        assert!(
            requests.next().is_none(),
            "nothing pending and asked to stop"
        );
    }

    #[test]
    fn a_file_change_waits_for_the_debounce() {
        let requests = Requests::default();
        let started = Instant::now();
        requests.file_changed();
        requests.file_changed();
        let job = requests.next().expect("the reload");
        assert!(job.reload);
        assert!(
            started.elapsed() >= DEBOUNCE,
            "read again only once the file has been quiet for {DEBOUNCE:?}"
        );
    }

    #[test]
    fn default_slider_spans_put_the_value_in_the_middle() {
        assert_eq!(around(0.5), (0.0, 1.0));
        assert_eq!(around(-2.0), (-4.0, 0.0));
        assert_eq!(around(0.0), (-1.0, 1.0));
    }
}
