//! Pictures of diagrams: `blocksim graph FILE --out fig.svg` (a block diagram drawn as SVG) and
//! `--format dot` (Graphviz DOT with one cluster per subsystem).
//!
//! Why hand-written: users compare the picture with the paper's figure, so it must come from
//! exactly what the engine runs (the loaded, flattened, compiled diagram), with no external
//! program to install. The layout is deliberately simple and predictable:
//!
//! - **x**: layers left to right by the longest path in the signal graph, after removing the
//!   back edges a depth-first search finds (feedback wires). A source block (a step) moves right
//!   next to the first block it feeds.
//! - **y**: subsystems are drawn *expanded*, as labelled dashed boxes around their inner blocks
//!   (paths like `ctrl/Ci` give the nesting). Each group (the top level, every subsystem) is a
//!   horizontal band; inside it the blocks and sub-bands follow the order of the group's file,
//!   consecutive blocks sharing a band. Bands never overlap, so neither do subsystem boxes.
//! - **wires**: orthogonal, with an arrow at the input port. A forward wire bends in the gap
//!   next to its target (or its source, or runs along a free horizontal channel when both
//!   straight routes would cross a block); a feedback wire leaves to the right, runs back in a
//!   lane reserved below the innermost subsystem holding both ends, and enters from the left.
//!
//! Blocks show their name, their type and their key parameter (the `tf` string of a transfer
//! function, the first fields of other types, as written in the file); a sum labels its inputs
//! with its signs, a block with several ports labels them.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;

use blocksim_engine::compile::Model;
use blocksim_engine::load::spec::{DiagramSpec, Value};

use crate::output;

/// `blocksim graph` arguments.
#[derive(Args)]
pub struct GraphArgs {
    /// The diagram file.
    pub file: PathBuf,
    /// Override a parameter: NAME=EXPR (repeatable).
    #[arg(long = "set", value_name = "NAME=EXPR")]
    pub set: Vec<String>,
    /// Write here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// `svg` or `dot` (default: from the extension of --out: .dot/.gv, else a picture, SVG, PNG
    /// or PDF by the extension).
    #[arg(long)]
    pub format: Option<String>,
}

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Svg,
    Dot,
}

/// Run `blocksim graph`.
pub fn command(args: &GraphArgs) -> Result<(), String> {
    let ext = args
        .out
        .as_ref()
        .and_then(|p| p.extension())
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let format = match (args.format.as_deref(), ext.as_deref()) {
        (Some("svg"), _) => Format::Svg,
        (Some("dot") | Some("gv"), _) => Format::Dot,
        (Some(other), _) => {
            return Err(format!("--format {other}: unknown format; valid: svg, dot"))
        }
        (None, Some("dot" | "gv")) => Format::Dot,
        (None, _) => Format::Svg,
    };
    // A picture to a file goes out as SVG, PNG or PDF by the extension (src/figure.rs), and an
    // unknown extension is refused before anything is drawn.
    let picture = match (&args.out, format) {
        (Some(path), Format::Svg) => Some(
            crate::figure::Format::of(path)
                .map_err(|e| format!("--out {e}, or .dot/.gv for Graphviz"))?,
        ),
        _ => None,
    };
    let model = crate::load(&args.file, &args.set)?;
    let text = render(&model, format);
    match (&args.out, picture) {
        (Some(path), Some(_)) => crate::figure::write(path, &text),
        (Some(path), None) => write_text(path, &text),
        (None, _) => crate::stdout::write_all(text.as_bytes()),
    }
}

/// Write `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), String> {
    output::write_atomically(path, |mut file| {
        use std::io::Write as _;
        file.write_all(text.as_bytes())
            .and_then(|()| file.flush())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))
    })
}

/// The picture of a compiled model in the given format.
pub fn render(model: &Model, format: Format) -> String {
    let graph = BlockGraph::build(model);
    match format {
        Format::Svg => graph.svg(),
        Format::Dot => graph.dot(),
    }
}

// Geometry (pixels).
const LAYER_GAP: f64 = 70.0;
const GROUP_PAD: f64 = 10.0;
const GROUP_LABEL: f64 = 18.0;
const V_GAP: f64 = 16.0;
const LANE: f64 = 9.0;
const MARGIN: f64 = 24.0;
const TITLE: f64 = 34.0;
const MAX_LINE: usize = 46;

struct Node {
    path: String,
    name: String,
    kind: String,
    param: Option<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// Labels drawn inside the box at the input ports (sum signs, port names).
    input_labels: Vec<String>,
    group: usize,
    layer: usize,
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

impl Node {
    fn in_y(&self, port: usize) -> f64 {
        self.y + self.h * (port as f64 + 1.0) / (self.inputs.len() as f64 + 1.0)
    }
    fn out_y(&self, port: usize) -> f64 {
        self.y + self.h * (port as f64 + 1.0) / (self.outputs.len() as f64 + 1.0)
    }
}

struct Wire {
    from: usize,
    from_port: usize,
    to: usize,
    to_port: usize,
    back: bool,
}

enum Child {
    Leaf(usize),
    Group(usize),
}

struct Group {
    /// `""` at top level, `ctrl/` for a subsystem (with the slash).
    prefix: String,
    name: String,
    file: PathBuf,
    depth: usize,
    children: Vec<Child>,
    /// Feedback lanes reserved at the bottom of the group, and their y positions.
    lanes: Vec<f64>,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

struct BlockGraph {
    title: String,
    nodes: Vec<Node>,
    wires: Vec<Wire>,
    groups: Vec<Group>,
    layer_x: Vec<f64>,
    layer_w: Vec<f64>,
    width: f64,
    height: f64,
}

/// A rough text width for the generic sans-serif font of the SVG.
fn text_width(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * size * 0.6
}

fn shorten(text: &str) -> String {
    if text.chars().count() <= MAX_LINE {
        text.to_string()
    } else {
        let mut s: String = text.chars().take(MAX_LINE - 1).collect();
        s.push('…');
        s
    }
}

/// A parameter value as written (expressions stay expressions).
fn show_value(v: &Value) -> String {
    match v {
        Value::Null => "~".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(x) => format!("{x}"),
        Value::Text(s) => s.clone(),
        Value::List(items) => format!(
            "[{}]",
            items.iter().map(show_value).collect::<Vec<_>>().join(", ")
        ),
        Value::Map(m) => format!(
            "{{{}}}",
            m.iter()
                .map(|(k, v)| format!("{k}: {}", show_value(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn parse_spec(file: &Path) -> Option<DiagramSpec> {
    let text = std::fs::read_to_string(file).ok()?;
    blocksim_engine::load::yaml::parse_diagram(&text).ok()
}

impl BlockGraph {
    fn build(model: &Model) -> BlockGraph {
        // Groups: every path prefix of a block, with the file it is written in.
        let mut groups = vec![Group {
            prefix: String::new(),
            name: String::new(),
            file: model.file().to_path_buf(),
            depth: 0,
            children: Vec::new(),
            lanes: Vec::new(),
            x0: 0.0,
            x1: 0.0,
            y0: 0.0,
            y1: 0.0,
        }];
        let mut group_of: HashMap<String, usize> = HashMap::from([(String::new(), 0)]);
        let mut specs: Vec<Option<DiagramSpec>> = vec![parse_spec(model.file())];
        let mut nodes = Vec::with_capacity(model.num_blocks());
        for info in (0..model.num_blocks()).map(|b| model.block(b)) {
            let parts: Vec<&str> = info.path().split('/').collect();
            let mut g = 0;
            let mut prefix = String::new();
            for part in &parts[..parts.len() - 1] {
                prefix.push_str(part);
                prefix.push('/');
                g = match group_of.get(&prefix) {
                    Some(&g) => g,
                    None => {
                        let parent = g;
                        let file = specs[parent]
                            .as_ref()
                            .and_then(|s| s.blocks.get(*part))
                            .and_then(|b| match b.fields.get("file") {
                                Some(Value::Text(f)) => Some(f.clone()),
                                _ => None,
                            })
                            .map(|f| {
                                groups[parent]
                                    .file
                                    .parent()
                                    .unwrap_or(Path::new(""))
                                    .join(f)
                            })
                            .unwrap_or_else(|| info.at().file.clone());
                        let ng = groups.len();
                        groups.push(Group {
                            prefix: prefix.clone(),
                            name: prefix.trim_end_matches('/').to_string(),
                            file: file.clone(),
                            depth: groups[parent].depth + 1,
                            children: Vec::new(),
                            lanes: Vec::new(),
                            x0: 0.0,
                            x1: 0.0,
                            y0: 0.0,
                            y1: 0.0,
                        });
                        specs.push(parse_spec(&file));
                        group_of.insert(prefix.clone(), ng);
                        ng
                    }
                };
            }
            let name = parts[parts.len() - 1].to_string();
            let fields = specs[g]
                .as_ref()
                .and_then(|s| s.blocks.get(&name))
                .map(|b| &b.fields);
            let param = fields.and_then(|f| {
                if let Some(tf) = f.get("tf") {
                    return Some(show_value(tf));
                }
                let shown: Vec<String> = f
                    .iter()
                    .filter(|(k, _)| info.kind() != "sum" || k.as_str() != "signs")
                    .take(2)
                    .map(|(k, v)| format!("{k}: {}", show_value(v)))
                    .collect();
                (!shown.is_empty()).then(|| shown.join(", "))
            });
            let signs: Option<Vec<String>> = match fields.and_then(|f| f.get("signs")) {
                Some(Value::Text(s)) if info.kind() == "sum" => {
                    Some(s.chars().map(|c| c.to_string()).collect())
                }
                _ => None,
            };
            let inputs = info.ports().inputs.clone();
            let input_labels = match signs {
                Some(s) if s.len() == inputs.len() => s,
                _ if inputs.len() > 1 => inputs.clone(),
                _ => vec![String::new(); inputs.len()],
            };
            nodes.push(Node {
                path: info.path().to_string(),
                name,
                kind: info.kind().to_string(),
                param: param.map(|p| shorten(&p)),
                inputs,
                outputs: info.ports().outputs.clone(),
                input_labels,
                group: g,
                layer: 0,
                x: 0.0,
                y: 0.0,
                w: 0.0,
                h: 0.0,
            });
        }
        // Children of each group in the order of its file.
        for g in 0..groups.len() {
            let prefix = groups[g].prefix.clone();
            let mut names: Vec<String> = specs[g]
                .as_ref()
                .map(|s| s.blocks.keys().cloned().collect())
                .unwrap_or_default();
            // Anything the file did not list (it always does) goes last.
            for n in nodes.iter().filter(|n| n.group == g) {
                if !names.contains(&n.name) {
                    names.push(n.name.clone());
                }
            }
            for (h, other) in groups.iter().enumerate() {
                if h != 0 && other.depth == groups[g].depth + 1 && other.prefix.starts_with(&prefix)
                {
                    let own = other.prefix[prefix.len()..]
                        .trim_end_matches('/')
                        .to_string();
                    if !names.contains(&own) {
                        names.push(own);
                    }
                }
            }
            let mut children = Vec::new();
            for name in names {
                if let Some(&h) = group_of.get(&format!("{prefix}{name}/")) {
                    children.push(Child::Group(h));
                } else if let Some(b) = nodes
                    .iter()
                    .position(|n| n.path == format!("{prefix}{name}"))
                {
                    children.push(Child::Leaf(b));
                }
            }
            groups[g].children = children;
        }

        // Wires: one per block input.
        let inputs = (0..nodes.len()).map(|b| model.inputs(b).len()).sum();
        let mut wires = Vec::with_capacity(inputs);
        for b in 0..nodes.len() {
            for (port, &signal) in model.inputs(b).iter().enumerate() {
                let (from, from_port) = model.signal_source(signal);
                wires.push(Wire {
                    from,
                    from_port,
                    to: b,
                    to_port: port,
                    back: false,
                });
            }
        }
        let mut graph = BlockGraph {
            title: model.name().to_string(),
            nodes,
            wires,
            groups,
            layer_x: Vec::new(),
            layer_w: Vec::new(),
            width: 0.0,
            height: 0.0,
        };
        graph.mark_back_edges();
        graph.assign_layers();
        graph.size_nodes();
        graph.place_x();
        let top = MARGIN + TITLE;
        let bottom = graph.place_group(0, top);
        graph.height = bottom + MARGIN;
        graph
    }

    /// Depth-first search from the sources (blocks without inputs first, then file order);
    /// a wire to a block on the stack is a back edge.
    fn mark_back_edges(&mut self) {
        let n = self.nodes.len();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (w, wire) in self.wires.iter().enumerate() {
            out[wire.from].push(w);
        }
        // 0 = unseen, 1 = on the stack, 2 = done.
        let mut state = vec![0u8; n];
        let mut roots: Vec<usize> = (0..n)
            .filter(|&b| self.nodes[b].inputs.is_empty())
            .collect();
        roots.extend(0..n);
        for root in roots {
            if state[root] != 0 {
                continue;
            }
            let mut stack = vec![(root, 0usize)];
            state[root] = 1;
            while let Some(&mut (b, ref mut next)) = stack.last_mut() {
                if *next < out[b].len() {
                    let w = out[b][*next];
                    *next += 1;
                    let to = self.wires[w].to;
                    match state[to] {
                        0 => {
                            state[to] = 1;
                            stack.push((to, 0));
                        }
                        1 => self.wires[w].back = true,
                        _ => {}
                    }
                } else {
                    state[b] = 2;
                    stack.pop();
                }
            }
        }
    }

    /// Longest path from the sources over forward wires; sources then move right next to the
    /// first block they feed.
    fn assign_layers(&mut self) {
        let n = self.nodes.len();
        let mut indegree = vec![0usize; n];
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for wire in self.wires.iter().filter(|w| !w.back) {
            indegree[wire.to] += 1;
            out[wire.from].push(wire.to);
        }
        let has_forward_input: Vec<bool> = indegree.iter().map(|&d| d > 0).collect();
        let mut layer = vec![0usize; n];
        let mut ready: Vec<usize> = (0..n).rev().filter(|&b| indegree[b] == 0).collect();
        let mut order = Vec::with_capacity(n);
        while let Some(b) = ready.pop() {
            order.push(b);
            for &to in &out[b] {
                layer[to] = layer[to].max(layer[b] + 1);
                indegree[to] -= 1;
                if indegree[to] == 0 {
                    ready.push(to);
                }
            }
        }
        for b in 0..n {
            if !has_forward_input[b] {
                if let Some(first) = out[b].iter().map(|&to| layer[to]).min() {
                    layer[b] = first.saturating_sub(1);
                }
            }
        }
        for (node, l) in self.nodes.iter_mut().zip(layer) {
            node.layer = l;
        }
    }

    fn size_nodes(&mut self) {
        for node in &mut self.nodes {
            let mut w = text_width(&node.name, 13.0).max(text_width(&node.kind, 11.0));
            if let Some(p) = &node.param {
                w = w.max(text_width(p, 11.0));
            }
            let label_w = node
                .input_labels
                .iter()
                .map(|l| text_width(l, 9.0))
                .fold(0.0, f64::max);
            let out_w = if node.outputs.len() > 1 {
                node.outputs
                    .iter()
                    .map(|l| text_width(l, 9.0))
                    .fold(0.0, f64::max)
            } else {
                0.0
            };
            node.w = (w + 2.0 * label_w.max(out_w) + 20.0).max(70.0);
            let lines: f64 = if node.param.is_some() { 3.0 } else { 2.0 };
            let ports = node.inputs.len().max(node.outputs.len()) as f64;
            node.h = (lines * 14.0 + 12.0).max(ports * 16.0 + 8.0);
        }
    }

    fn place_x(&mut self) {
        let layers = self.nodes.iter().map(|n| n.layer + 1).max().unwrap_or(0);
        let depth = self.groups.iter().map(|g| g.depth).max().unwrap_or(0) as f64;
        let gap = LAYER_GAP + 2.0 * GROUP_PAD * depth;
        self.layer_w = vec![0.0; layers];
        for node in &self.nodes {
            self.layer_w[node.layer] = self.layer_w[node.layer].max(node.w);
        }
        let mut x = MARGIN + GROUP_PAD * depth;
        self.layer_x = Vec::with_capacity(layers);
        for w in &self.layer_w {
            self.layer_x.push(x);
            x += w + gap;
        }
        for node in &mut self.nodes {
            node.x = self.layer_x[node.layer] + (self.layer_w[node.layer] - node.w) / 2.0;
        }
        self.width = x - gap + MARGIN + GROUP_PAD * depth;
    }

    /// Lay out group `g` as a band starting at `y`; returns the bottom of the band.
    fn place_group(&mut self, g: usize, y: f64) -> f64 {
        let top = y;
        let mut y = if g == 0 {
            y
        } else {
            y + GROUP_LABEL + GROUP_PAD
        };
        let children: Vec<Option<usize>> = self.groups[g]
            .children
            .iter()
            .map(|c| match c {
                Child::Leaf(_) => None,
                Child::Group(h) => Some(*h),
            })
            .collect();
        let leaves: Vec<Option<usize>> = self.groups[g]
            .children
            .iter()
            .map(|c| match c {
                Child::Leaf(b) => Some(*b),
                Child::Group(_) => None,
            })
            .collect();
        let mut k = 0;
        while k < children.len() {
            if let Some(h) = children[k] {
                y = self.place_group(h, y) + V_GAP;
                k += 1;
                continue;
            }
            // A run of consecutive blocks: one band, each layer's blocks stacked and centred.
            let mut run = Vec::new();
            while k < children.len() && children[k].is_none() {
                run.extend(leaves[k]);
                k += 1;
            }
            let mut per_layer: HashMap<usize, Vec<usize>> = HashMap::new();
            for &b in &run {
                per_layer.entry(self.nodes[b].layer).or_default().push(b);
            }
            let stack_h = |bs: &Vec<usize>, nodes: &[Node]| {
                bs.iter().map(|&b| nodes[b].h).sum::<f64>() + V_GAP * (bs.len() as f64 - 1.0)
            };
            let band = per_layer
                .values()
                .map(|bs| stack_h(bs, &self.nodes))
                .fold(0.0, f64::max);
            for bs in per_layer.values() {
                let mut yy = y + (band - stack_h(bs, &self.nodes)) / 2.0;
                for &b in bs {
                    self.nodes[b].y = yy;
                    yy += self.nodes[b].h + V_GAP;
                }
            }
            y += band + V_GAP;
        }
        // Feedback lanes of the wires whose innermost common group is this one.
        let lanes = self
            .wires
            .iter()
            .filter(|w| w.back && self.common_group(w.from, w.to) == g)
            .count();
        let mut lane_y = Vec::with_capacity(lanes);
        for i in 0..lanes {
            lane_y.push(y + LANE * i as f64);
        }
        y += LANE * lanes as f64;
        self.groups[g].lanes = lane_y;
        let bottom = if g == 0 {
            y
        } else {
            y - V_GAP + GROUP_PAD + 4.0
        };
        // Horizontal extent: the blocks and subgroups inside, padded.
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in &self.groups[g].children {
            let (a, b) = match c {
                Child::Leaf(b) => (self.nodes[*b].x, self.nodes[*b].x + self.nodes[*b].w),
                Child::Group(h) => (self.groups[*h].x0, self.groups[*h].x1),
            };
            x0 = x0.min(a);
            x1 = x1.max(b);
        }
        if !x0.is_finite() {
            (x0, x1) = (MARGIN, MARGIN + 60.0);
        }
        let label = format!("{} ({})", self.groups[g].name, self.file_name(g));
        let x1 = (x1 + GROUP_PAD).max(x0 - GROUP_PAD + text_width(&label, 11.0) + 12.0);
        self.width = self.width.max(x1 + MARGIN);
        let grp = &mut self.groups[g];
        grp.x0 = x0 - GROUP_PAD;
        grp.x1 = x1;
        grp.y0 = top;
        grp.y1 = bottom;
        bottom
    }

    fn file_name(&self, g: usize) -> String {
        self.groups[g]
            .file
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The innermost group holding both blocks.
    fn common_group(&self, a: usize, b: usize) -> usize {
        let (pa, pb) = (
            &self.groups[self.nodes[a].group].prefix,
            &self.groups[self.nodes[b].group].prefix,
        );
        let mut common = String::new();
        for (x, y) in pa.split_inclusive('/').zip(pb.split_inclusive('/')) {
            if x != y {
                break;
            }
            common.push_str(x);
        }
        self.groups
            .iter()
            .position(|g| g.prefix == common)
            .unwrap_or(0)
    }

    /// Does the horizontal segment at `y` from `x0` to `x1` cross a block other than the
    /// wire's own ends?
    fn crosses(&self, y: f64, x0: f64, x1: f64, skip: [usize; 2]) -> bool {
        let (lo, hi) = (x0.min(x1), x0.max(x1));
        self.nodes.iter().enumerate().any(|(b, n)| {
            !skip.contains(&b) && y > n.y - 3.0 && y < n.y + n.h + 3.0 && n.x < hi && n.x + n.w > lo
        })
    }

    /// The polyline of every wire.
    fn routes(&self) -> Vec<Vec<(f64, f64)>> {
        let layers = self.layer_x.len();
        // Vertical tracks used in each gap (the gap after layer l), to spread the bends.
        let mut used_after: Vec<usize> = vec![0; layers + 1];
        let mut used_before: Vec<usize> = vec![0; layers + 1];
        let depth = self.groups.iter().map(|g| g.depth).max().unwrap_or(0) as f64;
        let gap = LAYER_GAP + 2.0 * GROUP_PAD * depth;
        let track = |k: usize| 6.0 + 5.0 * (k % ((gap / 2.0 - 8.0) / 5.0).max(1.0) as usize) as f64;
        let mut lane_next: Vec<usize> = vec![0; self.groups.len()];
        let mut routes = Vec::with_capacity(self.wires.len());
        for wire in &self.wires {
            let (s, t) = (&self.nodes[wire.from], &self.nodes[wire.to]);
            let (sx, sy) = (s.x + s.w, s.out_y(wire.from_port));
            let (tx, ty) = (t.x, t.in_y(wire.to_port));
            let skip = [wire.from, wire.to];
            let after_source = self.layer_x[s.layer] + self.layer_w[s.layer];
            let before_target = self.layer_x[t.layer];
            if wire.back || t.layer <= s.layer {
                let g = self.common_group(wire.from, wire.to);
                let lane = lane_next[g];
                lane_next[g] += 1;
                let ly = self.groups[g]
                    .lanes
                    .get(lane)
                    .copied()
                    .unwrap_or(self.height - MARGIN);
                let xa = after_source + track(used_after[s.layer]);
                used_after[s.layer] += 1;
                let xb = before_target - track(used_before[t.layer]);
                used_before[t.layer] += 1;
                routes.push(vec![
                    (sx, sy),
                    (xa, sy),
                    (xa, ly),
                    (xb, ly),
                    (xb, ty),
                    (tx, ty),
                ]);
                continue;
            }
            if (sy - ty).abs() < 0.5 && !self.crosses(sy, sx, tx, skip) {
                routes.push(vec![(sx, sy), (tx, ty)]);
                continue;
            }
            let xb = before_target - track(used_before[t.layer]);
            if !self.crosses(sy, sx, xb, skip) {
                used_before[t.layer] += 1;
                routes.push(vec![(sx, sy), (xb, sy), (xb, ty), (tx, ty)]);
                continue;
            }
            let xa = after_source + track(used_after[s.layer]);
            if !self.crosses(ty, xa, tx, skip) {
                used_after[s.layer] += 1;
                routes.push(vec![(sx, sy), (xa, sy), (xa, ty), (tx, ty)]);
                continue;
            }
            // A free horizontal channel: just above or below some block, nearest the ends.
            used_after[s.layer] += 1;
            used_before[t.layer] += 1;
            let mut candidates: Vec<f64> = self
                .nodes
                .iter()
                .flat_map(|n| [n.y - V_GAP / 2.0, n.y + n.h + V_GAP / 2.0])
                .filter(|&y| !self.crosses(y, xa, xb, skip))
                .collect();
            candidates.sort_by(|a, b| {
                ((a - sy).abs() + (a - ty).abs()).total_cmp(&((b - sy).abs() + (b - ty).abs()))
            });
            let cy = candidates.first().copied().unwrap_or(self.height - MARGIN);
            routes.push(vec![
                (sx, sy),
                (xa, sy),
                (xa, cy),
                (xb, cy),
                (xb, ty),
                (tx, ty),
            ]);
        }
        routes
    }

    fn svg(&self) -> String {
        let mut s = String::new();
        let (w, h) = (self.width.ceil(), self.height.ceil());
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
        );
        let _ = writeln!(
            s,
            r##"<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" markerHeight="7" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#333"/></marker></defs>"##
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{MARGIN}" y="{}" font-size="16" font-weight="bold">{}</text>"#,
            MARGIN + 14.0,
            esc(&self.title)
        );
        // Subsystem boxes, outermost first.
        let mut order: Vec<usize> = (1..self.groups.len()).collect();
        order.sort_by_key(|&g| self.groups[g].depth);
        for g in order {
            let grp = &self.groups[g];
            let shade = 250 - 6 * (grp.depth.min(5) as u8);
            let _ = writeln!(
                s,
                r##"<g class="subsystem" id="{}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" rx="6" fill="rgb({shade},{shade},255)" stroke="#6a7fb5" stroke-dasharray="6 3"/><text x="{:.1}" y="{:.1}" font-size="11" fill="#34495e"><tspan font-weight="bold">{}</tspan> ({})</text></g>"##,
                esc(&grp.name),
                grp.x0,
                grp.y0,
                grp.x1 - grp.x0,
                grp.y1 - grp.y0,
                grp.x0 + 6.0,
                grp.y0 + 13.0,
                esc(&grp.name),
                esc(&self.file_name(g))
            );
        }
        // Wires under the blocks.
        for (route, wire) in self.routes().iter().zip(&self.wires) {
            let points: Vec<String> = route
                .iter()
                .map(|(x, y)| format!("{x:.1},{y:.1}"))
                .collect();
            let colour = if wire.back { "#b03a2e" } else { "#333" };
            let _ = writeln!(
                s,
                r#"<polyline class="wire" data-from="{}" data-to="{}" points="{}" fill="none" stroke="{colour}" stroke-width="1.2" marker-end="url(#arrow)"/>"#,
                esc(&self.nodes[wire.from].path),
                esc(&self.nodes[wire.to].path),
                points.join(" ")
            );
        }
        for node in &self.nodes {
            let cx = node.x + node.w / 2.0;
            let _ = write!(
                s,
                r##"<g class="block" id="{}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" rx="3" fill="#fffdf5" stroke="#222" stroke-width="1.3"/>"##,
                esc(&node.path),
                node.x,
                node.y,
                node.w,
                node.h
            );
            let lines = if node.param.is_some() { 3.0 } else { 2.0 };
            let mut ty = node.y + (node.h - lines * 14.0) / 2.0 + 11.0;
            let _ = write!(
                s,
                r#"<text x="{cx:.1}" y="{ty:.1}" font-size="13" font-weight="bold" text-anchor="middle">{}</text>"#,
                esc(&node.name)
            );
            ty += 14.0;
            let _ = write!(
                s,
                r##"<text x="{cx:.1}" y="{ty:.1}" font-size="11" font-style="italic" fill="#555" text-anchor="middle">{}</text>"##,
                esc(&node.kind)
            );
            if let Some(p) = &node.param {
                ty += 14.0;
                let _ = write!(
                    s,
                    r##"<text x="{cx:.1}" y="{ty:.1}" font-size="11" fill="#1a5276" text-anchor="middle">{}</text>"##,
                    esc(p)
                );
            }
            for (k, label) in node.input_labels.iter().enumerate() {
                if !label.is_empty() {
                    let _ = write!(
                        s,
                        r##"<text x="{:.1}" y="{:.1}" font-size="9" fill="#7b241c">{}</text>"##,
                        node.x + 3.0,
                        node.in_y(k) + 3.0,
                        esc(label)
                    );
                }
            }
            if node.outputs.len() > 1 {
                for (k, label) in node.outputs.iter().enumerate() {
                    let _ = write!(
                        s,
                        r##"<text x="{:.1}" y="{:.1}" font-size="9" fill="#7b241c" text-anchor="end">{}</text>"##,
                        node.x + node.w - 3.0,
                        node.out_y(k) + 3.0,
                        esc(label)
                    );
                }
            }
            s.push_str("</g>\n");
        }
        s.push_str("</svg>\n");
        s
    }

    fn dot(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "digraph \"{}\" {{", dot_esc(&self.title));
        let _ = writeln!(s, "  rankdir=LR;");
        let _ = writeln!(s, "  compound=true;");
        let _ = writeln!(
            s,
            "  node [shape=box, style=rounded, fontname=\"Helvetica\", fontsize=10];"
        );
        let _ = writeln!(
            s,
            "  edge [fontname=\"Helvetica\", fontsize=8, arrowsize=0.7];"
        );
        self.dot_group(0, 1, &mut s);
        for wire in &self.wires {
            let (from, to) = (&self.nodes[wire.from], &self.nodes[wire.to]);
            let mut attrs = Vec::new();
            if from.outputs.len() > 1 {
                attrs.push(format!(
                    "taillabel=\"{}\"",
                    dot_esc(&from.outputs[wire.from_port])
                ));
            }
            if let Some(l) = to.input_labels.get(wire.to_port).filter(|l| !l.is_empty()) {
                attrs.push(format!("headlabel=\"{}\"", dot_esc(l)));
            }
            if wire.back {
                attrs.push("color=\"#b03a2e\"".into());
            }
            let attrs = if attrs.is_empty() {
                String::new()
            } else {
                format!(" [{}]", attrs.join(", "))
            };
            let _ = writeln!(
                s,
                "  \"{}\" -> \"{}\"{attrs};",
                dot_esc(&from.path),
                dot_esc(&to.path)
            );
        }
        s.push_str("}\n");
        s
    }

    fn dot_group(&self, g: usize, indent: usize, s: &mut String) {
        let pad = "  ".repeat(indent);
        for child in &self.groups[g].children {
            match child {
                Child::Leaf(b) => {
                    let n = &self.nodes[*b];
                    let mut label = format!("{}\\n{}", dot_esc(&n.name), dot_esc(&n.kind));
                    if let Some(p) = &n.param {
                        let _ = write!(label, "\\n{}", dot_esc(p));
                    }
                    let _ = writeln!(s, "{pad}\"{}\" [label=\"{label}\"];", dot_esc(&n.path));
                }
                Child::Group(h) => {
                    let grp = &self.groups[*h];
                    let _ = writeln!(s, "{pad}subgraph \"cluster_{}\" {{", dot_esc(&grp.name));
                    let _ = writeln!(
                        s,
                        "{pad}  label=\"{} ({})\"; style=\"dashed,rounded\"; color=\"#6a7fb5\";",
                        dot_esc(&grp.name),
                        dot_esc(&self.file_name(*h))
                    );
                    self.dot_group(*h, indent + 1, s);
                    let _ = writeln!(s, "{pad}}}");
                }
            }
        }
    }
}

fn esc(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn dot_esc(text: &str) -> String {
    text.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}
