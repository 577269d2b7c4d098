//! Loading: diagram files -> one flat list of built blocks with resolved wiring.
//!
//! Subsystems are flattened here. Their blocks get scoped names (`ctrl/Ci`), their `inport` and
//! `outport` blocks become plain wires (they cost nothing at run time), and a subsystem's
//! `params:` are evaluated in the parent's scope and passed to the child file as overrides of
//! its own `params:`. The child sees nothing else of the parent's scope: a subsystem file is
//! a function of its parameters, like a masked Simulink subsystem.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::block::{Block, Ports};
use crate::error::{Error, Location, Result};
use crate::load::expr::{Functions, Scope};
use crate::load::params;
use crate::load::registry::{value_to_number, BlockArgs, BlockType, ParamDoc, ParamKind, Registry};
use crate::load::source::{DiagramSource, FileSystem};
use crate::load::spec::{BlockSpec, DiagramSpec, Inputs, PlotSpec, SimulationSpec, Value};
use crate::load::yaml::{self, SourceMap};
use crate::suggest::did_you_mean;

/// How deep subsystems may nest (a guard against runaway recursion through distinct files).
const MAX_NESTING: usize = 32;

/// The most blocks a diagram may have once flattened, unless its `simulation:` section raises
/// it with `max_blocks`: eight files under 1 KB, each including the next ten times, reached
/// 10^6 blocks and 4.4 GB in 90 s. About 3 KB of memory per block; the paper's diagrams have
/// under a hundred.
pub(crate) const DEFAULT_MAX_BLOCKS: usize = 100_000;

/// A signal: output `port` of leaf block `block` (indices into [`Diagram::blocks`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct SignalRef {
    pub(crate) block: usize,
    pub(crate) port: usize,
}

/// A built block with its resolved inputs.
pub(crate) struct LeafBlock {
    /// Scoped name, e.g. `ctrl/Ci`.
    pub(crate) path: String,
    /// The YAML type name.
    pub(crate) kind: String,
    pub(crate) block: Box<dyn Block>,
    pub(crate) ports: Ports,
    /// One signal per input port.
    pub(crate) inputs: Vec<SignalRef>,
    /// Where the block is written.
    pub(crate) at: Location,
}

/// A loaded, flattened diagram: every block built, every wire resolved. What
/// [`compile`](crate::compile::compile) takes; its parts are the engine's own.
pub struct Diagram {
    pub(crate) name: String,
    pub(crate) file: PathBuf,
    /// The top-level parameters, evaluated (after `--set` overrides).
    pub(crate) scope: Scope,
    pub(crate) simulation: SimulationSpec,
    pub(crate) blocks: Vec<LeafBlock>,
    /// Recorded signals: (name as written, signal).
    pub(crate) record: Vec<(String, SignalRef)>,
    pub(crate) plot: Option<PlotSpec>,
    /// Where the top-level file's `simulation:` options are written (for the compile stage's
    /// option errors).
    pub(crate) options_at: OptionLocations,
    /// Every file read (canonical paths, the top level first, each once): what the CLI must
    /// never write a result over.
    pub(crate) files: Vec<PathBuf>,
    /// Every name a signal answers to: `blk`, `blk.port`, `blk.0`, `sub`, `sub.out`, `sub/inner`.
    pub(crate) signals: HashMap<String, SignalRef>,
}

/// Where each option of the top-level file's `simulation:` section is written, looked up
/// while the file's text is at hand: the compile stage evaluates and checks the options and
/// locates its errors with this, without the YAML layer.
#[derive(Clone, Debug)]
pub(crate) struct OptionLocations {
    file: PathBuf,
    /// The line of every option the section writes, by its name.
    lines: HashMap<String, usize>,
    /// The section's own line (None: the file has no `simulation:`).
    section: Option<usize>,
}

impl OptionLocations {
    fn from_source(file: &Path, source: &SourceMap) -> OptionLocations {
        let lines = source
            .entries("simulation")
            .filter_map(|(option, _)| {
                let line = source.field("simulation", option, option)?;
                Some((option.to_string(), line))
            })
            .collect();
        OptionLocations {
            file: file.to_path_buf(),
            lines,
            section: source.top_key("simulation"),
        }
    }

    /// Where `option` is at fault: its line when the section writes it, else the section's
    /// line, else the file alone (an option left at its default, wrong with another one).
    pub(crate) fn of(&self, option: &str) -> Location {
        Location::new(&self.file, self.lines.get(option).copied().or(self.section))
    }
}

/// The `subsystem` type, which the loader handles itself; registered so `blocksim blocks`
/// lists it (the blocks crate registers the `inport`/`outport` markers).
pub fn register_structural(registry: &mut Registry) {
    registry.register(BlockType {
        name: "subsystem",
        summary: "Includes another diagram file as a block; its inport/outport blocks are its ports",
        inputs: "one per `inport` block inside (named as those blocks, ordered by their `port`, else file order)",
        outputs: "one per `outport` block inside",
        params: &[
            ParamDoc {
                name: "file",
                kind: ParamKind::Text,
                default: None,
                doc: "the diagram file, relative to the including file",
            },
            ParamDoc {
                name: "params",
                kind: ParamKind::Map,
                default: Some("{}"),
                doc: "values for the file's params, evaluated in the including file's scope",
            },
        ],
        build: |_| Err(crate::load::registry::BuildError::new("handled by the loader")),
    });
}

/// Load a diagram file, apply `--set` overrides to its params, build and wire every block.
pub fn load(path: &Path, overrides: &[(String, String)], registry: &Registry) -> Result<Diagram> {
    load_with(path, overrides, registry, &|_| {})
}

/// [`load`], with `edit` applied to every file's spec (the top level's and each subsystem's)
/// right after it is read: how the CLI's `--rig` points every hardware block elsewhere.
pub fn load_with(
    path: &Path,
    overrides: &[(String, String)],
    registry: &Registry,
    edit: &dyn Fn(&mut DiagramSpec),
) -> Result<Diagram> {
    load_from(&FileSystem::default(), path, overrides, registry, edit)
}

/// [`load_with`] reading every file, the top one at `path` included, through `source`: the
/// loader does no I/O of its own.
pub fn load_from(
    source: &dyn DiagramSource,
    path: &Path,
    overrides: &[(String, String)],
    registry: &Registry,
    edit: &dyn Fn(&mut DiagramSpec),
) -> Result<Diagram> {
    let text = source.read(path).map_err(|e| Error::Read {
        path: path.to_path_buf(),
        source: e,
    })?;
    let mut loader = Loader {
        registry,
        source,
        edit,
        nodes: Vec::new(),
        by_path: HashMap::new(),
        leaves: Vec::new(),
        chain: Vec::new(),
        files: Vec::new(),
        max_blocks: DEFAULT_MAX_BLOCKS,
    };
    let top = loader.load_file(path, text, overrides, "", None, &Location::new(path, None))?;
    let TopLevel {
        spec,
        scope,
        source,
    } = top;
    // Resolve every leaf's inputs.
    let mut resolved = Vec::with_capacity(loader.leaves.len());
    for leaf in &loader.leaves {
        let mut inputs = Vec::with_capacity(leaf.ports.inputs.len());
        let node = &loader.nodes[leaf.node];
        let per_port = loader.assign_ports(node, &leaf.ports.inputs)?;
        for (port_name, reference) in leaf.ports.inputs.iter().zip(per_port) {
            let reference = reference.ok_or_else(|| Error::Wiring {
                at: node.at.clone(),
                block: node.path.clone(),
                port: Some(port_name.clone()),
                message: format!(
                    "input `{port_name}` is not connected; every input must be driven (this block's inputs: {})",
                    leaf.ports.inputs.join(", ")
                ),
            })?;
            inputs.push(loader.resolve(&reference, &node.prefix, &node.at, &node.path, 0)?);
        }
        resolved.push(inputs);
    }

    let mut record = Vec::with_capacity(spec.record.len());
    let record_line = source.top_key("record");
    for name in &spec.record {
        let at = Location::new(path, record_line);
        let signal = loader
            .resolve(name, "", &at, "record", 0)
            .map_err(|e| match e {
                Error::Wiring { message, .. } => Error::Record {
                    at: at.clone(),
                    message,
                },
                other => other,
            })?;
        record.push((name.clone(), signal));
    }

    // Every name a signal can be referred to by, for `freq --to` and friends.
    let mut signals = HashMap::new();
    for (path, &idx) in &loader.by_path {
        let node = &loader.nodes[idx];
        let at = node.at.clone();
        match &node.kind {
            NodeKind::Leaf(leaf) => {
                for (port, name) in loader.leaves[*leaf].ports.outputs.iter().enumerate() {
                    let signal = SignalRef { block: *leaf, port };
                    if port == 0 {
                        signals.insert(path.clone(), signal);
                    }
                    signals.insert(format!("{path}.{name}"), signal);
                    signals.insert(format!("{path}.{port}"), signal);
                }
            }
            NodeKind::Subsystem { outports, .. } => {
                for (port, name) in outports.iter().enumerate() {
                    if let Ok(signal) = loader.resolve(&format!("{path}.{name}"), "", &at, "", 0) {
                        if port == 0 {
                            signals.insert(path.clone(), signal);
                        }
                        signals.insert(format!("{path}.{name}"), signal);
                    }
                }
            }
            NodeKind::Outport | NodeKind::Inport { .. } => {
                if let Ok(signal) = loader.resolve(path, "", &at, "", 0) {
                    signals.insert(path.clone(), signal);
                }
            }
        }
    }

    let leaves = std::mem::take(&mut loader.leaves);
    let blocks = leaves
        .into_iter()
        .zip(resolved)
        .map(|(leaf, inputs)| {
            let node = &loader.nodes[leaf.node];
            LeafBlock {
                path: node.path.clone(),
                kind: node.kind_name.clone(),
                block: leaf.block,
                ports: leaf.ports,
                inputs,
                at: node.at.clone(),
            }
        })
        .collect();

    Ok(Diagram {
        name: spec
            .name
            .clone()
            .unwrap_or_else(|| path.display().to_string()),
        file: path.to_path_buf(),
        scope,
        simulation: spec.simulation.clone(),
        blocks,
        record,
        plot: spec.plot.clone(),
        options_at: OptionLocations::from_source(path, &source),
        signals,
        files: loader.files,
    })
}

struct TopLevel {
    spec: DiagramSpec,
    scope: Scope,
    source: SourceMap,
}

enum NodeKind {
    Leaf(usize),
    Subsystem {
        inports: Vec<String>,
        outports: Vec<String>,
    },
    /// Input `index` of the subsystem node `subsystem` (None at top level).
    Inport {
        subsystem: Option<usize>,
        index: usize,
    },
    Outport,
}

struct Node {
    path: String,
    /// The scope prefix of the file the node is written in (`""` or `ctrl/`).
    prefix: String,
    kind: NodeKind,
    kind_name: String,
    inputs: Inputs,
    at: Location,
}

struct PendingLeaf {
    node: usize,
    block: Box<dyn Block>,
    ports: Ports,
}

/// A file's `params:` evaluated with the overrides it is given (an error located at the
/// parameter, or at `--set` for a command-line override of the top file).
fn file_scope(
    spec: &DiagramSpec,
    source: &SourceMap,
    path: &Path,
    overrides: &[(String, String)],
    prefix: &str,
    functions: &Functions,
) -> Result<Scope> {
    let outer = Scope::with_functions(functions.clone());
    let scope = params::evaluate(&spec.params, overrides, &outer).map_err(|e| {
        let line = source
            .entry("params", &e.param)
            .or_else(|| source.top_key("params"));
        Error::Param {
            at: if overrides.iter().any(|(n, _)| *n == e.param) && prefix.is_empty() {
                Location::new(format!("{} (--set)", path.display()), None)
            } else {
                Location::new(path, line)
            },
            param: e.param,
            message: e.message,
        }
    })?;
    Ok(scope)
}

/// A subsystem block of a file, loaded after the file's own blocks: (node, name, block).
type PendingSubsystem = (usize, String, BlockSpec);
/// An inport or outport in a file: (declared `port`, position in the file, name).
type PortEntry = (f64, usize, String);

struct Loader<'r> {
    registry: &'r Registry,
    source: &'r dyn DiagramSource,
    edit: &'r dyn Fn(&mut DiagramSpec),
    nodes: Vec<Node>,
    by_path: HashMap<String, usize>,
    leaves: Vec<PendingLeaf>,
    /// The files being loaded, outermost first: (canonical path for the recursion check,
    /// path as reached for messages).
    chain: Vec<(PathBuf, PathBuf)>,
    /// The limit on `nodes.len()` (every block of every file, as flattened).
    max_blocks: usize,
    /// Canonical paths of every file read so far, each once.
    files: Vec<PathBuf>,
}

impl Loader<'_> {
    fn load_file(
        &mut self,
        path: &Path,
        text: String,
        overrides: &[(String, String)],
        prefix: &str,
        parent: Option<usize>,
        included_at: &Location,
    ) -> Result<TopLevel> {
        let (spec, source) = self.parse_file(path, &text)?;
        self.enter_file(path, prefix, included_at)?;
        let scope = file_scope(
            &spec,
            &source,
            path,
            overrides,
            prefix,
            self.registry.functions(),
        )?;
        if parent.is_none() {
            self.max_blocks = max_blocks(&spec, &scope, path, &source)?;
        }
        let (subsystems, inport_order, outport_order) =
            self.add_nodes(path, &spec, &source, &scope, prefix, parent)?;
        self.order_ports(prefix, parent, inport_order, outport_order);
        // Then the subsystems, each in its own prefix.
        for (node_index, name, block) in subsystems {
            self.load_subsystem(path, &source, &scope, prefix, node_index, &name, &block)?;
        }
        self.chain.pop();
        Ok(TopLevel {
            spec,
            scope,
            source,
        })
    }

    /// Parse one file's text (a YAML error located in it) and apply the host's edit hook.
    fn parse_file(&self, path: &Path, text: &str) -> Result<(DiagramSpec, SourceMap)> {
        let mut spec = yaml::parse_diagram(text).map_err(|e| Error::Yaml {
            at: Location {
                file: path.to_path_buf(),
                line: e.line,
                column: e.column,
            },
            message: e.message,
        })?;
        (self.edit)(&mut spec);
        let source = SourceMap::new(text);
        Ok((spec, source))
    }

    /// Refuse a file that includes itself or nests too deep; note it as read and as the
    /// innermost file being loaded.
    fn enter_file(&mut self, path: &Path, prefix: &str, included_at: &Location) -> Result<()> {
        let canonical = self.source.identity(path);
        if self.chain.iter().any(|(c, _)| *c == canonical) {
            let mut cycle: Vec<String> = self
                .chain
                .iter()
                .map(|(c, _)| c.display().to_string())
                .collect();
            cycle.push(canonical.display().to_string());
            return Err(Error::Block {
                at: included_at.clone(),
                block: prefix.trim_end_matches('/').to_string(),
                param: Some("file".into()),
                message: format!(
                    "recursive subsystem: {} includes itself ({})",
                    path.display(),
                    cycle.join(" -> ")
                ),
            });
        }
        if self.chain.len() >= MAX_NESTING {
            return Err(Error::Block {
                at: included_at.clone(),
                block: prefix.trim_end_matches('/').to_string(),
                param: Some("file".into()),
                message: format!("subsystems nested deeper than {MAX_NESTING} levels"),
            });
        }
        if !self.files.contains(&canonical) {
            self.files.push(canonical.clone());
        }
        self.chain.push((canonical, path.to_path_buf()));
        Ok(())
    }

    /// First pass over one file's blocks: create their nodes (so that references may point
    /// forward) and build the leaves through the registry; returns the subsystems to load next
    /// and the declared order of the file's inports and outports.
    fn add_nodes(
        &mut self,
        path: &Path,
        spec: &DiagramSpec,
        source: &SourceMap,
        scope: &Scope,
        prefix: &str,
        parent: Option<usize>,
    ) -> Result<(Vec<PendingSubsystem>, Vec<PortEntry>, Vec<PortEntry>)> {
        // First pass: create the nodes of this file so that references may point forward.
        let mut inport_order: Vec<(f64, usize, String)> = Vec::new();
        let mut outport_order: Vec<(f64, usize, String)> = Vec::new();
        let mut subsystems: Vec<(usize, String, BlockSpec)> = Vec::new();
        for (position, (name, block)) in spec.blocks.iter().enumerate() {
            let at = Location::new(path, source.entry("blocks", name));
            check_block_name(name, &at)?;
            let full = format!("{prefix}{name}");
            let node_index = self.nodes.len();
            if node_index >= self.max_blocks {
                let files: Vec<String> = self
                    .chain
                    .iter()
                    .map(|(_, p)| p.display().to_string())
                    .collect();
                return Err(Error::Block {
                    at,
                    block: full,
                    param: None,
                    message: format!(
                        "the diagram has more than {} blocks with its subsystems flattened (reached through {}); raise `max_blocks` in the top file's `simulation:` section if that many are meant",
                        self.max_blocks,
                        files.join(" -> ")
                    ),
                });
            }
            let kind = match block.kind.as_str() {
                "subsystem" => {
                    subsystems.push((node_index, name.clone(), block.clone()));
                    NodeKind::Subsystem {
                        inports: Vec::new(),
                        outports: Vec::new(),
                    }
                }
                "inport" | "outport" => {
                    // An empty `port:` is the default, as for every other block's fields.
                    let order = match block.fields.get("port") {
                        Some(v) if *v != Value::Null => {
                            value_to_number(v, scope).map_err(|m| Error::Block {
                                at: at.clone(),
                                block: full.clone(),
                                param: Some("port".into()),
                                message: m,
                            })?
                        }
                        _ => f64::INFINITY,
                    };
                    if let Some(extra) = block.fields.keys().find(|k| *k != "port") {
                        return Err(unknown_field(
                            &full,
                            &block.kind,
                            extra,
                            &["port"],
                            source,
                            path,
                            name,
                        ));
                    }
                    if block.kind == "inport" {
                        if !matches!(block.inputs, Inputs::None) {
                            return Err(Error::Wiring {
                                at,
                                block: full,
                                port: None,
                                message: "an inport has no inputs: it is driven by the subsystem's input of the same name".into(),
                            });
                        }
                        inport_order.push((order, position, name.clone()));
                        NodeKind::Inport {
                            subsystem: parent,
                            index: 0,
                        }
                    } else {
                        outport_order.push((order, position, name.clone()));
                        NodeKind::Outport
                    }
                }
                other => {
                    let block_type = self.registry.get(other).ok_or_else(|| Error::Block {
                        at: Location::new(path, source.field("blocks", name, "type")),
                        block: full.clone(),
                        param: None,
                        message: format!(
                            "unknown block type `{other}`{}; `blocksim blocks` lists them all",
                            did_you_mean(other, self.registry.names())
                        ),
                    })?;
                    let doc_names: Vec<&str> = block_type.params.iter().map(|p| p.name).collect();
                    if let Some(extra) = block
                        .fields
                        .keys()
                        .find(|k| !doc_names.contains(&k.as_str()))
                    {
                        return Err(unknown_field(
                            &full, other, extra, &doc_names, source, path, name,
                        ));
                    }
                    let args =
                        BlockArgs::new(block_type, &block.fields, scope).with_dir(path.parent());
                    let built = (block_type.build)(&mut { args }).map_err(|e| Error::Block {
                        at: Location::new(
                            path,
                            e.param
                                .as_deref()
                                .and_then(|p| source.field("blocks", name, p))
                                .or(at.line),
                        ),
                        block: full.clone(),
                        param: e.param.clone(),
                        message: e.message,
                    })?;
                    let ports = built.ports();
                    self.leaves.push(PendingLeaf {
                        node: node_index,
                        block: built,
                        ports,
                    });
                    NodeKind::Leaf(self.leaves.len() - 1)
                }
            };
            self.nodes.push(Node {
                path: full.clone(),
                prefix: prefix.to_string(),
                kind,
                kind_name: block.kind.clone(),
                inputs: block.inputs.clone(),
                at,
            });
            self.by_path.insert(full, node_index);
        }

        Ok((subsystems, inport_order, outport_order))
    }

    /// Number this file's inports and outports in their declared order and give the parent
    /// subsystem node its port names.
    fn order_ports(
        &mut self,
        prefix: &str,
        parent: Option<usize>,
        mut inport_order: Vec<PortEntry>,
        mut outport_order: Vec<PortEntry>,
    ) {
        // Port order of this file's inports/outports (for the parent subsystem node).
        inport_order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        outport_order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (index, (_, _, name)) in inport_order.iter().enumerate() {
            let node = self.by_path[&format!("{prefix}{name}")];
            self.nodes[node].kind = NodeKind::Inport {
                subsystem: parent,
                index,
            };
        }
        if let Some(parent) = parent {
            self.nodes[parent].kind = NodeKind::Subsystem {
                inports: inport_order.into_iter().map(|(_, _, n)| n).collect(),
                outports: outport_order.into_iter().map(|(_, _, n)| n).collect(),
            };
        }
    }

    /// Check a subsystem block's fields, evaluate the `params:` it passes, read its file and
    /// load that in the subsystem's prefix.
    #[allow(clippy::too_many_arguments)]
    fn load_subsystem(
        &mut self,
        path: &Path,
        source: &SourceMap,
        scope: &Scope,
        prefix: &str,
        node_index: usize,
        name: &str,
        block: &BlockSpec,
    ) -> Result<()> {
        let full = format!("{prefix}{name}");
        let at = self.nodes[node_index].at.clone();
        if let Some(extra) = block.fields.keys().find(|k| *k != "file" && *k != "params") {
            return Err(unknown_field(
                &full,
                "subsystem",
                extra,
                &["file", "params"],
                source,
                path,
                name,
            ));
        }
        let file = match block.fields.get("file") {
            Some(Value::Text(f)) => f.clone(),
            other => {
                return Err(Error::Block {
                    at,
                    block: full,
                    param: Some("file".into()),
                    message: format!(
                        "a subsystem needs `file: path/to/diagram.yaml` (relative to this file), found {}",
                        other.map(Value::kind).unwrap_or("nothing")
                    ),
                })
            }
        };
        let child_path = self.source.resolve(&file, path);
        let mut child_overrides = Vec::new();
        match block.fields.get("params") {
            None | Some(Value::Null) => {}
            Some(Value::Map(map)) => {
                for (param, value) in map {
                    let v = value_to_number(value, scope).map_err(|m| Error::Block {
                        at: Location::new(path, source.field("blocks", name, param).or(at.line)),
                        block: full.clone(),
                        param: Some(format!("params.{param}")),
                        message: m,
                    })?;
                    child_overrides.push((param.clone(), format_exact(v)));
                }
            }
            Some(other) => {
                return Err(Error::Block {
                    at,
                    block: full,
                    param: Some("params".into()),
                    message: format!("expected a map of parameter values, found {}", other.kind()),
                })
            }
        }
        let file_line = Location::new(path, source.field("blocks", name, "file").or(at.line));
        let read_error = |message: String| Error::Block {
            at: file_line.clone(),
            block: full.clone(),
            param: Some("file".into()),
            message,
        };
        if file.trim().is_empty() {
            return Err(read_error(
                "the subsystem's `file` is empty: give the path of a diagram file".into(),
            ));
        }
        let child_text = match self.source.read(&child_path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(read_error(format!(
                    "subsystem file {} does not exist",
                    child_path.display()
                )))
            }
            Err(e) if e.kind() == std::io::ErrorKind::InvalidInput => {
                return Err(read_error(format!(
                    "subsystem file {} is not a regular file",
                    child_path.display()
                )))
            }
            Err(e) => {
                return Err(Error::Read {
                    path: child_path,
                    source: e,
                })
            }
        };
        self.load_file(
            &child_path,
            child_text,
            &child_overrides,
            &format!("{full}/"),
            Some(node_index),
            &Location::new(path, source.field("blocks", name, "file").or(at.line)),
        )
        .map_err(|e| match e {
            // A parameter the parent passes that the child does not have.
            Error::Param {
                at: _,
                param,
                message,
            } if child_overrides.iter().any(|(n, _)| *n == param) => Error::Block {
                at: Location::new(path, source.field("blocks", name, &param).or(at.line)),
                block: full.clone(),
                param: Some(format!("params.{param}")),
                message,
            },
            other => other,
        })?;
        Ok(())
    }

    /// Assign a node's `in:` entries to port names; `None` for an undriven port.
    fn assign_ports(&self, node: &Node, port_names: &[String]) -> Result<Vec<Option<String>>> {
        let wiring_error = |port: Option<String>, message: String| Error::Wiring {
            at: node.at.clone(),
            block: node.path.clone(),
            port,
            message,
        };
        let describe_ports = || {
            if port_names.is_empty() {
                "it has no inputs".to_string()
            } else {
                format!("its inputs are {}", port_names.join(", "))
            }
        };
        let mut assigned = vec![None; port_names.len()];
        match &node.inputs {
            Inputs::None => {}
            Inputs::One(s) => {
                if port_names.is_empty() {
                    return Err(wiring_error(
                        None,
                        format!("`in: {s}` given, but {}", describe_ports()),
                    ));
                }
                assigned[0] = Some(s.clone());
            }
            Inputs::List(list) => {
                if list.len() > port_names.len() {
                    return Err(wiring_error(
                        None,
                        format!(
                            "{} inputs given, but {} ({} port{}); port {} is out of range",
                            list.len(),
                            describe_ports(),
                            port_names.len(),
                            if port_names.len() == 1 { "" } else { "s" },
                            port_names.len()
                        ),
                    ));
                }
                for (slot, s) in assigned.iter_mut().zip(list) {
                    *slot = Some(s.clone());
                }
            }
            Inputs::Map(map) => {
                for (port, s) in map {
                    let index = port_index(port_names, port).ok_or_else(|| {
                        wiring_error(
                            Some(port.clone()),
                            format!(
                                "no input port `{port}`{}; {}",
                                did_you_mean(port, port_names.iter().map(String::as_str)),
                                describe_ports()
                            ),
                        )
                    })?;
                    if assigned[index].is_some() {
                        return Err(wiring_error(
                            Some(port_names[index].clone()),
                            format!("input `{}` is driven twice", port_names[index]),
                        ));
                    }
                    assigned[index] = Some(s.clone());
                }
            }
        }
        Ok(assigned)
    }

    /// Resolve a signal name written in the file with scope `prefix` to a leaf output.
    fn resolve(
        &self,
        reference: &str,
        prefix: &str,
        at: &Location,
        user: &str,
        depth: usize,
    ) -> Result<SignalRef> {
        let wiring_error = |message: String| Error::Wiring {
            at: at.clone(),
            block: user.to_string(),
            port: None,
            message,
        };
        if depth > 4 * MAX_NESTING {
            return Err(wiring_error(format!(
                "signal `{reference}` is a loop of inport/outport wires with no block on it"
            )));
        }
        let (path, port) = split_port(reference.trim());
        let full = format!("{prefix}{path}");
        let Some(&node_index) = self.by_path.get(&full) else {
            let candidates: Vec<&str> = self
                .by_path
                .keys()
                .filter_map(|k| k.strip_prefix(prefix))
                .collect();
            return Err(wiring_error(format!(
                "unknown signal `{reference}`{}",
                did_you_mean(path, candidates.iter().copied())
            )));
        };
        let node = &self.nodes[node_index];
        match &node.kind {
            NodeKind::Leaf(leaf) => {
                let outputs = &self.leaves[*leaf].ports.outputs;
                if outputs.is_empty() {
                    return Err(wiring_error(format!(
                        "`{path}` ({}) has no outputs to connect",
                        node.kind_name
                    )));
                }
                let port = match port {
                    None => 0,
                    Some(p) => port_index(outputs, p).ok_or_else(|| {
                        wiring_error(format!(
                            "`{path}` has no output `{p}`{}; its outputs are {}",
                            did_you_mean(p, outputs.iter().map(String::as_str)),
                            outputs.join(", ")
                        ))
                    })?,
                };
                Ok(SignalRef { block: *leaf, port })
            }
            NodeKind::Subsystem { outports, .. } => {
                if outports.is_empty() {
                    return Err(wiring_error(format!(
                        "subsystem `{path}` has no outport blocks"
                    )));
                }
                let index = match port {
                    None => 0,
                    Some(p) => port_index(outports, p).ok_or_else(|| {
                        wiring_error(format!(
                            "subsystem `{path}` has no output `{p}`{}; its outputs are {}",
                            did_you_mean(p, outports.iter().map(String::as_str)),
                            outports.join(", ")
                        ))
                    })?,
                };
                self.resolve(&outports[index], &format!("{full}/"), at, user, depth + 1)
            }
            NodeKind::Outport => {
                let reference = self.single_input(node)?;
                self.resolve(&reference, &node.prefix, &node.at, &node.path, depth + 1)
            }
            NodeKind::Inport { subsystem, index } => {
                let Some(sub) = subsystem else {
                    return Err(wiring_error(format!(
                        "`{path}` is an inport of the top-level diagram: nothing drives it (inports are for files included as subsystems)"
                    )));
                };
                let sub_node = &self.nodes[*sub];
                let NodeKind::Subsystem { inports, .. } = &sub_node.kind else {
                    unreachable!("an inport's parent is a subsystem node");
                };
                let assigned = self.assign_ports(sub_node, inports)?;
                let reference = assigned[*index].clone().ok_or_else(|| Error::Wiring {
                    at: sub_node.at.clone(),
                    block: sub_node.path.clone(),
                    port: Some(inports[*index].clone()),
                    message: format!(
                        "subsystem input `{}` is not connected (its inputs: {})",
                        inports[*index],
                        inports.join(", ")
                    ),
                })?;
                self.resolve(
                    &reference,
                    &sub_node.prefix,
                    &sub_node.at,
                    &sub_node.path,
                    depth + 1,
                )
            }
        }
    }

    fn single_input(&self, node: &Node) -> Result<String> {
        let assigned = self.assign_ports(node, &["u".to_string()])?;
        assigned[0].clone().ok_or_else(|| Error::Wiring {
            at: node.at.clone(),
            block: node.path.clone(),
            port: Some("u".into()),
            message: "outport is not connected: give `in: [signal]`".into(),
        })
    }
}

/// The top-level file's `simulation: {max_blocks: N}`, else [`DEFAULT_MAX_BLOCKS`].
fn max_blocks(spec: &DiagramSpec, scope: &Scope, path: &Path, source: &SourceMap) -> Result<usize> {
    let Some(value) = &spec.simulation.max_blocks else {
        return Ok(DEFAULT_MAX_BLOCKS);
    };
    let option_error = |message: String| Error::Option {
        at: Location::new(
            path,
            source
                .field("simulation", "max_blocks", "max_blocks")
                .or_else(|| source.entry("simulation", "max_blocks"))
                .or_else(|| source.top_key("simulation")),
        ),
        option: "max_blocks".into(),
        message,
    };
    let n = value_to_number(value, scope).map_err(option_error)?;
    if !((1.0..=1e9).contains(&n) && n.fract() == 0.0) {
        return Err(option_error(format!(
            "must be a whole number from 1 to 1e9, got {n}"
        )));
    }
    Ok(n as usize)
}

/// `blk.port` -> (`blk`, Some(`port`)); block names cannot contain dots.
fn split_port(reference: &str) -> (&str, Option<&str>) {
    match reference.rsplit_once('.') {
        Some((path, port)) if !path.is_empty() && !port.is_empty() => (path, Some(port)),
        _ => (reference, None),
    }
}

/// A port given by name or by 0-based number.
fn port_index(names: &[String], port: &str) -> Option<usize> {
    names
        .iter()
        .position(|n| n == port)
        .or_else(|| port.parse::<usize>().ok().filter(|&i| i < names.len()))
}

fn check_block_name(name: &str, at: &Location) -> Result<()> {
    let valid = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        && !name.starts_with(|c: char| c.is_ascii_digit());
    if valid {
        Ok(())
    } else {
        Err(Error::Block {
            at: at.clone(),
            block: name.to_string(),
            param: None,
            message: "a block name is letters, digits, `_` and `-`, starting with a letter or `_` (`.` selects a port and `/` a subsystem's block)".into(),
        })
    }
}

fn unknown_field(
    block: &str,
    kind: &str,
    field: &str,
    valid: &[&str],
    source: &SourceMap,
    path: &Path,
    name: &str,
) -> Error {
    let mut valid_list: Vec<&str> = vec!["type", "in"];
    valid_list.extend_from_slice(valid);
    Error::Block {
        at: Location::new(path, source.field("blocks", name, field)),
        block: block.to_string(),
        param: None,
        message: format!(
            "unknown field `{field}` for a `{kind}` block{}; valid fields: {}",
            did_you_mean(field, valid.iter().copied()),
            valid_list.join(", ")
        ),
    }
}

/// A decimal that parses back to exactly `v` (Rust's shortest round-trip form).
fn format_exact(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        // Not parseable as a number: the child's evaluation reports it as non-numeric.
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_err(yaml: &str, name: &str) -> String {
        let dir = std::env::temp_dir().join(format!("blocksim-load-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("top.yaml");
        std::fs::write(&path, yaml).unwrap();
        let e = load(&path, &[], &Registry::new())
            .err()
            .expect("an error")
            .to_string();
        let _ = std::fs::remove_dir_all(&dir);
        e
    }

    #[test]
    fn subsystem_file_must_be_a_regular_file() {
        // `file: /dev/zero` used to be read until memory ran out; a directory gave no line.
        let e = load_err("blocks:\n  s: {type: subsystem, file: /dev/zero}\n", "dev");
        assert!(
            e.contains("top.yaml:2: block `s`, parameter `file`")
                && e.contains("not a regular file"),
            "{e}"
        );
        let e = load_err("blocks:\n  s: {type: subsystem, file: /tmp}\n", "dir");
        assert!(
            e.contains("top.yaml:2") && e.contains("not a regular file"),
            "{e}"
        );
        let e = load_err("blocks:\n  s: {type: subsystem, file: \"\"}\n", "empty");
        assert!(
            e.contains("top.yaml:2") && e.contains("`file` is empty"),
            "{e}"
        );
        let e = load(Path::new("/dev/zero"), &[], &Registry::new())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
}
