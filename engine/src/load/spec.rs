//! The diagram file model: what a YAML diagram says, before anything is evaluated.
//!
//! Serde types with `deny_unknown_fields`, so a misspelt key is an error. Values that may be
//! expressions stay [`Value`]s here; they are evaluated at compile time in the diagram's scope.

use indexmap::IndexMap;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A scalar or structured field value, independent of the YAML library.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Value {
    /// `null`, `~` or an empty value.
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// A number literal (integers included); an expression is [`Value::Text`].
    Number(f64),
    /// A string: a name, a file, or an expression a block's field evaluates.
    Text(String),
    /// A sequence (a vector, or a matrix as a list of rows).
    List(Vec<Value>),
    /// A mapping, in the order written.
    Map(IndexMap<String, Value>),
}

impl Value {
    /// A short description of the kind of value, for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Null => "nothing",
            Value::Bool(_) => "a boolean",
            Value::Number(_) => "a number",
            Value::Text(_) => "a string",
            Value::List(_) => "a list",
            Value::Map(_) => "a map",
        }
    }
}

/// A whole diagram file.
///
/// The `JsonSchema` derives here give the editor schema (`blocksim schema`) its sections; the
/// doc comments become its descriptions, so they are written for users.
#[derive(Clone, Debug, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DiagramSpec {
    /// The diagram's name (documentation only).
    #[serde(default)]
    pub name: Option<String>,
    /// What the diagram shows (documentation only).
    #[serde(default)]
    pub description: Option<String>,
    /// Parameters: name -> number or expression of other parameters, evaluated in dependency
    /// order; `--set NAME=EXPR` overrides one.
    #[serde(default)]
    #[schemars(schema_with = "schema_hooks::params")]
    pub params: IndexMap<String, Value>,
    /// Solver settings; every number may be an expression of the parameters.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// Blocks in file order: name -> block (`type`, `in`, and the type's own fields).
    #[serde(default)]
    #[schemars(schema_with = "schema_hooks::blocks_placeholder")]
    pub blocks: IndexMap<String, BlockSpec>,
    /// Signals to record, in column order.
    #[serde(default)]
    pub record: Vec<String>,
    /// Plot layout (panels of recorded signals); used by the CLI's `--plot`.
    #[serde(default)]
    pub plot: Option<PlotSpec>,
}

/// Solver settings. Every numeric field may be an expression.
#[derive(Clone, Debug, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSpec {
    /// Start time.
    #[schemars(schema_with = "schema_hooks::number")]
    pub start: Option<Value>,
    /// Stop time.
    #[schemars(schema_with = "schema_hooks::number")]
    pub stop: Option<Value>,
    /// The integration method: `dopri5` (adaptive Dormand–Prince 5(4), like ode45) or a
    /// fixed-step method, which needs `step`.
    #[schemars(schema_with = "schema_hooks::solver")]
    pub solver: Option<String>,
    /// Relative tolerance of the adaptive solver, in (0, 1).
    #[schemars(schema_with = "schema_hooks::number")]
    pub rtol: Option<Value>,
    /// Absolute tolerance of the adaptive solver, > 0.
    #[schemars(schema_with = "schema_hooks::number")]
    pub atol: Option<Value>,
    /// The largest step (default: a fiftieth of the run's span).
    #[schemars(schema_with = "schema_hooks::number")]
    pub max_step: Option<Value>,
    /// A step that would have to go below this is an error (default: none).
    #[schemars(schema_with = "schema_hooks::number")]
    pub min_step: Option<Value>,
    /// The adaptive solver's first step (default: chosen from the derivatives).
    #[schemars(schema_with = "schema_hooks::number")]
    pub initial_step: Option<Value>,
    /// The fixed step of `euler` and `rk4`.
    #[schemars(schema_with = "schema_hooks::number")]
    pub step: Option<Value>,
    /// Record on this uniform grid (from the dense output) instead of at every accepted step.
    #[schemars(schema_with = "schema_hooks::number")]
    pub output_step: Option<Value>,
    /// The largest spacing of the points inside a step at which zero-crossing functions are
    /// checked (default: none, the step's quarter points only).
    #[schemars(schema_with = "schema_hooks::number")]
    pub zero_crossing_interval: Option<Value>,
    /// A budget of solver steps (accepted and rejected); the run fails when it is spent.
    #[schemars(schema_with = "schema_hooks::number")]
    pub max_steps: Option<Value>,
    /// A budget of recorded rows.
    #[schemars(schema_with = "schema_hooks::number")]
    pub max_rows: Option<Value>,
    /// The most blocks the diagram may have once its subsystems are flattened (read while
    /// loading, from the top-level file only).
    #[schemars(schema_with = "schema_hooks::number")]
    pub max_blocks: Option<Value>,
}

/// One block: its type, its inputs and its type-specific fields.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct BlockSpec {
    /// The block type's registered name (`type:` in the file).
    #[serde(rename = "type")]
    pub kind: String,
    /// What drives its inputs (`in:` in the file; none when absent).
    #[serde(rename = "in", default)]
    pub inputs: Inputs,
    /// Every other field; the block type says which are valid.
    #[serde(flatten)]
    pub fields: IndexMap<String, Value>,
}

/// A block's inputs: a list in port order, or a map by port name. Each entry names a signal:
/// `blk` (output port 0 of `blk`), `blk.2` or `blk.name` (another port), `sub/inner` inside a
/// subsystem.
#[derive(Clone, Debug, Default, Deserialize, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Inputs {
    /// No inputs (a source).
    #[default]
    None,
    /// The one input's signal.
    One(String),
    /// One signal per input port, in port order.
    List(Vec<String>),
    /// Input port name -> signal.
    Map(IndexMap<String, String>),
}

/// The `plot:` section: the panels `blocksim run --plot` draws.
#[derive(Clone, Debug, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// The figure's title.
    #[serde(default)]
    pub title: Option<String>,
    /// The figure's width in pixels.
    #[serde(default)]
    pub width: Option<u32>,
    /// The figure's height in pixels.
    #[serde(default)]
    pub height: Option<u32>,
    /// The time axis of every panel, `[lo, hi]` (default: the run's span).
    #[serde(default)]
    pub xlim: Option<[f64; 2]>,
    /// The panels, top to bottom.
    pub panels: Vec<PanelSpec>,
}

/// One panel of a plot.
#[derive(Clone, Debug, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PanelSpec {
    /// The panel's title.
    #[serde(default)]
    pub title: Option<String>,
    /// The recorded signals drawn in this panel.
    pub signals: Vec<String>,
    /// The x axis label.
    #[serde(default)]
    pub xlabel: Option<String>,
    /// The y axis label.
    #[serde(default)]
    pub ylabel: Option<String>,
    /// The y axis, `[lo, hi]` (default: the curves' span with margins).
    #[serde(default)]
    pub ylim: Option<[f64; 2]>,
    /// Legend texts of signals, `{plant.y: "y (plant)"}` (default: the signal's name).
    #[serde(default)]
    pub labels: IndexMap<String, String>,
}

/// The `schema_with` hooks of the derives above: the shapes serde's types do not say. The rest
/// of the editor schema is `crate::schema`'s.
mod schema_hooks {
    use schemars::{json_schema, Schema, SchemaGenerator};

    /// A number or an expression of the parameters (or empty: the default).
    pub(crate) fn number(_: &mut SchemaGenerator) -> Schema {
        json_schema!({"type": ["number", "string", "null"]})
    }

    /// A solver name: `crate::schema::diagram_schema` fills in the names, which are the compile
    /// stage's.
    pub(crate) fn solver(_: &mut SchemaGenerator) -> Schema {
        json_schema!({"enum": []})
    }

    /// `params:` values, as `params.rs` evaluates them: numbers or expression strings, or the long
    /// form `{value: EXPR, range: [lo, hi]}` (a slider's span in `blocksim view`; that lo < hi is
    /// the loader's check, not a shape).
    pub(crate) fn params(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "type": ["object", "null"],
            "additionalProperties": {"anyOf": [
                {"type": ["number", "string"]},
                {
                    "type": "object",
                    "properties": {
                        "value": {"type": ["number", "string"], "description": "The parameter's value: a number or an expression."},
                        "range": {
                            "type": "array",
                            "items": {"type": "number"},
                            "minItems": 2,
                            "maxItems": 2,
                            "description": "[lo, hi]: the span of this parameter's slider in `blocksim view`; a run ignores it."
                        }
                    },
                    "required": ["value"],
                    "additionalProperties": false
                }
            ]},
        })
    }

    /// `blocks:` before `crate::schema::diagram_schema` fills in the registry's types.
    pub(crate) fn blocks_placeholder(_: &mut SchemaGenerator) -> Schema {
        json_schema!({"type": "object"})
    }
}
