//! The block registry: YAML type name -> constructor, with the documentation of each type's
//! ports and parameters. `blocksim blocks` prints it, and [`BlockArgs`] validates a block's fields
//! against the same list, so the documentation cannot drift from what the code accepts.

#![warn(missing_docs)]

use indexmap::IndexMap;

use crate::block::Block;
use crate::load::expr::{self, Function, Functions, PolynomialFunction, Scope};
use crate::load::spec::Value;
use crate::load::tf::{self, TransferFunction};

/// The kind of value a parameter takes: for `blocksim blocks` and for the JSON type of the
/// field in the editor schema (`schema.rs`), so it must say what the block's reader accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// A number or an expression of the diagram's parameters.
    Number,
    /// A list of numbers or expressions.
    NumberList,
    /// A list of rows, each a list of numbers or expressions (a table).
    Rows,
    /// A matrix: a list of rows as [`ParamKind::Rows`], or a number for 1 x 1.
    Matrix,
    /// `true` or `false` (also 1 or 0).
    Boolean,
    /// A string.
    Text,
    /// A rational expression in `s`.
    TransferFunction,
    /// A rational expression in `z` (a discrete transfer function).
    DiscreteTransferFunction,
    /// A map of sub-fields (hardware settings, templates).
    Map,
}

impl ParamKind {
    /// The kind as `blocksim blocks` prints it.
    pub fn describe(self) -> &'static str {
        match self {
            ParamKind::Number => "number",
            ParamKind::NumberList => "list of numbers",
            ParamKind::Rows => "list of rows of numbers",
            ParamKind::Matrix => "matrix: list of rows, or a number",
            ParamKind::Boolean => "true or false",
            ParamKind::Text => "text",
            ParamKind::TransferFunction => "transfer function in s",
            ParamKind::DiscreteTransferFunction => "transfer function in z",
            ParamKind::Map => "map",
        }
    }
}

/// One documented parameter of a block type.
#[derive(Clone, Copy, Debug)]
pub struct ParamDoc {
    /// The field's name in YAML.
    pub name: &'static str,
    /// What kind of value it takes.
    pub kind: ParamKind,
    /// The default, as written in a diagram; `None` when the parameter is required (or when
    /// it is one of a group of alternatives, such as `tf` or `num`/`den`).
    pub default: Option<&'static str>,
    /// One line of documentation.
    pub doc: &'static str,
}

/// Constructor of a block from its fields.
pub type BuildFn = fn(&mut BlockArgs) -> Result<Box<dyn Block>, BuildError>;

/// One block type.
#[derive(Clone, Copy)]
pub struct BlockType {
    /// The YAML `type` name.
    pub name: &'static str,
    /// One line: what the block does.
    pub summary: &'static str,
    /// Input ports, as documentation (e.g. "in1..inN, one per sign").
    pub inputs: &'static str,
    /// Output ports, as documentation.
    pub outputs: &'static str,
    /// The parameters, in listing order.
    pub params: &'static [ParamDoc],
    /// The constructor from the block's fields.
    pub build: BuildFn,
}

/// A failure building one block; the engine adds the file, line and block name.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// The parameter at fault, if one is.
    pub param: Option<String>,
    /// What is wrong, in words.
    pub message: String,
}

impl BuildError {
    /// An error about the block as a whole.
    pub fn new(message: impl Into<String>) -> BuildError {
        BuildError {
            param: None,
            message: message.into(),
        }
    }
    /// An error about one parameter.
    pub fn param(param: &str, message: impl Into<String>) -> BuildError {
        BuildError {
            param: Some(param.to_string()),
            message: message.into(),
        }
    }
}

/// Every block type the loader knows, in the order `blocksim blocks` lists them.
/// With the block types, the functions diagram expressions may call: the built-in math ones,
/// and what the host registers with [`Registry::register_function`] (scalar-valued) and
/// [`Registry::register_polynomial`] (polynomials in `s`, for transfer functions).
#[derive(Clone, Default)]
pub struct Registry {
    types: IndexMap<&'static str, BlockType>,
    functions: Functions,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Registry {
        Registry::default()
    }

    /// Add a type; a later registration of the same name replaces the earlier one.
    pub fn register(&mut self, block_type: BlockType) {
        self.types.insert(block_type.name, block_type);
    }

    /// The type of this name.
    pub fn get(&self, name: &str) -> Option<&BlockType> {
        self.types.get(name)
    }

    /// Every type, in registration order.
    pub fn types(&self) -> impl Iterator<Item = &BlockType> {
        self.types.values()
    }

    /// Every type's name, in registration order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.types.keys().copied()
    }

    /// Add a function diagram expressions may call (in `params:`, in any numeric field, in a
    /// transfer function's constant subexpressions, in an `fcn` of parameters); a later
    /// registration of the same name replaces the earlier one.
    ///
    /// # Panics
    /// When the name is not an identifier or is reserved: a built-in math function
    /// ([`expr::BUILTINS`]), the constants `pi` and `e`, or `s`. This is a mistake in the
    /// host's code, found the first time the registry is built.
    pub fn register_function(&mut self, function: Function) {
        self.functions.register(function);
    }

    /// Add a function whose value is a polynomial in `s`, callable only inside a transfer
    /// function (a `tf:` field; elsewhere its call is an error saying so), its arguments
    /// constants. `function.f` returns the coefficients in **ascending** powers of `s`
    /// (`[c0, c1, c2]` is `c0 + c1 s + c2 s^2`). Scalar and polynomial functions share one
    /// namespace: a later registration of the same name, of either kind, replaces the earlier
    /// one.
    ///
    /// # Panics
    /// As [`Registry::register_function`].
    pub fn register_polynomial(&mut self, function: PolynomialFunction) {
        self.functions.register_polynomial(function);
    }

    /// The functions expressions may call: the built-in ones, then the registered ones (both
    /// kinds) in registration order.
    pub fn functions(&self) -> &Functions {
        &self.functions
    }
}

/// The fields of one block, with typed accessors that evaluate expressions in the diagram's
/// scope. Each accessor checks that the parameter is one the block type documents.
pub struct BlockArgs<'a> {
    block_type: &'a BlockType,
    fields: &'a IndexMap<String, Value>,
    scope: &'a Scope,
    dir: Option<&'a std::path::Path>,
}

impl<'a> BlockArgs<'a> {
    /// The fields of one block, with the parameters in scope to evaluate them.
    pub fn new(
        block_type: &'a BlockType,
        fields: &'a IndexMap<String, Value>,
        scope: &'a Scope,
    ) -> BlockArgs<'a> {
        BlockArgs {
            block_type,
            fields,
            scope,
            dir: None,
        }
    }

    /// Builder: the directory of the diagram file the block is in (file names in a block's
    /// fields, such as `from_file`'s, are relative to it).
    pub fn with_dir(mut self, dir: Option<&'a std::path::Path>) -> BlockArgs<'a> {
        self.dir = dir;
        self
    }

    /// The directory of the block's diagram file, when loaded from a file.
    pub fn dir(&self) -> Option<&std::path::Path> {
        self.dir
    }

    /// The scope the block's expressions are evaluated in.
    pub fn scope(&self) -> &Scope {
        self.scope
    }

    fn raw(&self, name: &str) -> Option<&'a Value> {
        debug_assert!(
            self.block_type.params.iter().any(|p| p.name == name),
            "block type `{}` reads undocumented parameter `{name}`",
            self.block_type.name
        );
        match self.fields.get(name) {
            None | Some(Value::Null) => None,
            Some(v) => Some(v),
        }
    }

    /// Is the field present?
    pub fn has(&self, name: &str) -> bool {
        self.raw(name).is_some()
    }

    /// A required number.
    pub fn number(&self, name: &str) -> Result<f64, BuildError> {
        self.opt_number(name)?
            .ok_or_else(|| BuildError::param(name, format!("missing required parameter `{name}`")))
    }

    /// A number with a default.
    pub fn number_or(&self, name: &str, default: f64) -> Result<f64, BuildError> {
        Ok(self.opt_number(name)?.unwrap_or(default))
    }

    /// An optional number.
    pub fn opt_number(&self, name: &str) -> Result<Option<f64>, BuildError> {
        match self.raw(name) {
            None => Ok(None),
            Some(v) => value_to_number(v, self.scope)
                .map(Some)
                .map_err(|m| BuildError::param(name, m)),
        }
    }

    /// A required finite number.
    pub fn finite(&self, name: &str) -> Result<f64, BuildError> {
        let v = self.number(name)?;
        check_finite(name, v)
    }

    /// A finite number with a default.
    pub fn finite_or(&self, name: &str, default: f64) -> Result<f64, BuildError> {
        let v = self.number_or(name, default)?;
        check_finite(name, v)
    }

    /// A list of numbers (each may be an expression).
    pub fn numbers(&self, name: &str) -> Result<Option<Vec<f64>>, BuildError> {
        match self.raw(name) {
            None => Ok(None),
            Some(Value::List(items)) => items
                .iter()
                .map(|v| value_to_number(v, self.scope).map_err(|m| BuildError::param(name, m)))
                .collect::<Result<Vec<f64>, _>>()
                .map(Some),
            Some(other) => Err(BuildError::param(
                name,
                format!("expected a list of numbers, found {}", other.kind()),
            )),
        }
    }

    /// An optional string.
    pub fn text(&self, name: &str) -> Result<Option<&'a str>, BuildError> {
        match self.raw(name) {
            None => Ok(None),
            Some(Value::Text(s)) => Ok(Some(s.as_str())),
            Some(other) => Err(BuildError::param(
                name,
                format!("expected a string, found {}", other.kind()),
            )),
        }
    }

    /// A raw structured field (for maps of settings).
    pub fn value(&self, name: &str) -> Option<&'a Value> {
        self.raw(name)
    }

    /// The transfer function given by `tf_field` (a rational expression in `s`) or by the
    /// `num`/`den` coefficient lists (highest power first). Exactly one form must be used.
    pub fn transfer_function(&self, tf_field: &str) -> Result<TransferFunction, BuildError> {
        self.transfer_function_in(tf_field, "s")
    }

    /// [`BlockArgs::transfer_function`] in the variable `var` (`z` for a discrete transfer
    /// function); `num`/`den` are then in descending powers of `var`.
    pub fn transfer_function_in(
        &self,
        tf_field: &str,
        var: &str,
    ) -> Result<TransferFunction, BuildError> {
        let has_tf = self.has(tf_field);
        let num = self.numbers("num")?;
        let den = self.numbers("den")?;
        match (has_tf, num, den) {
            (true, None, None) => {
                let text = match self.raw(tf_field) {
                    Some(Value::Text(s)) => s.clone(),
                    Some(Value::Number(x)) => format!("{x}"),
                    Some(other) => {
                        return Err(BuildError::param(
                            tf_field,
                            format!("expected a rational expression in {var}, found {}", other.kind()),
                        ))
                    }
                    None => unreachable!("has() said the field is present"),
                };
                let parsed = expr::parse(&text, self.scope.functions())
                    .map_err(|e| BuildError::param(tf_field, describe_expr_error(&text, &e)))?;
                tf::from_expr_in(&parsed, self.scope, var)
                    .map_err(|e| BuildError::param(tf_field, describe_expr_error(&text, &e)))
            }
            (false, Some(num), Some(den)) => tf::from_coefficients(&num, &den)
                .map_err(|e| BuildError::param("den", e.message)),
            (false, None, None) => Err(BuildError::param(
                tf_field,
                format!("missing transfer function: give `{tf_field}: \"...\"` (a rational expression in {var}) or `num:` and `den:` lists"),
            )),
            (true, _, _) => Err(BuildError::param(
                tf_field,
                format!("give either `{tf_field}` or `num`/`den`, not both"),
            )),
            (false, Some(_), None) => Err(BuildError::param("den", "`num` given without `den`")),
            (false, None, Some(_)) => Err(BuildError::param("num", "`den` given without `num`")),
        }
    }
}

fn check_finite(name: &str, v: f64) -> Result<f64, BuildError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(BuildError::param(
            name,
            format!("`{name}` must be a finite number, got {v}"),
        ))
    }
}

/// Evaluate a field value that should be a number: a number, or an expression string.
pub fn value_to_number(v: &Value, scope: &Scope) -> Result<f64, String> {
    match v {
        Value::Number(x) => Ok(*x),
        Value::Text(s) => {
            let e = expr::parse(s, scope.functions()).map_err(|e| describe_expr_error(s, &e))?;
            e.eval(scope).map_err(|e| describe_expr_error(s, &e))
        }
        other => Err(format!(
            "expected a number or an expression, found {}",
            other.kind()
        )),
    }
}

/// `message in "text" at column N`.
/// A long text is quoted around the column only ([`crate::error::quote_around`]).
pub fn describe_expr_error(text: &str, e: &expr::ExprError) -> String {
    match e.column {
        Some(c) => {
            let part = crate::error::quote_around(text, c);
            format!("{} in \"{part}\" at column {c}", e.message)
        }
        None => format!("{} in \"{}\"", e.message, crate::error::quote(text)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::expr::Arity;

    /// A function a host might register: the hypotenuse, refusing negative lengths.
    const HYPOT: Function = Function {
        name: "hypot",
        arity: Arity::Between(1, 2),
        args: "a[, b]",
        doc: "sqrt(a^2 + b^2)",
        f: |a| {
            if a.iter().any(|x| *x < 0.0) {
                return Err("`hypot`: lengths must be >= 0".into());
            }
            Ok(a.iter().map(|x| x * x).sum::<f64>().sqrt())
        },
    };

    #[test]
    fn registered_functions_are_called_from_expressions() {
        let mut registry = Registry::new();
        registry.register_function(HYPOT);
        let scope = Scope::with_functions(registry.functions().clone());
        // 3-4-5 triangle; one argument is its own length.
        assert_eq!(expr::eval_str("hypot(3, 4)", &scope), Ok(5.0));
        assert_eq!(expr::eval_str("2*hypot(7)", &scope), Ok(14.0));
        let e = expr::eval_str("1 + hypot(1, 2, 3)", &scope).unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.column),
            (
                "wrong number of arguments to 'hypot': expected 1 to 2, got 3",
                Some(5)
            )
        );
        let e = expr::eval_str("hypot(-1, 0)", &scope).unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.column),
            ("`hypot`: lengths must be >= 0", Some(1))
        );
        // Registered after the built-ins, in registration order.
        let names: Vec<_> = registry.functions().iter().map(|f| f.name).collect();
        assert_eq!(names.last(), Some(&"hypot"));
        assert_eq!(names.len(), expr::BUILTINS.len() + 1);
    }

    #[test]
    fn unregistered_functions_are_unknown_with_a_near_match() {
        let mut registry = Registry::new();
        registry.register_function(HYPOT);
        let with = Scope::with_functions(registry.functions().clone());
        let e = expr::eval_str("2*hypt(1)", &with).unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.column),
            ("unknown function 'hypt' (did you mean 'hypot'?)", Some(3))
        );
        // Without the registration the engine knows only its math functions.
        let e = expr::eval_str("hypot(3, 4)", &Scope::default()).unwrap_err();
        assert!(e.message.starts_with("unknown function 'hypot'"), "{e}");
        assert_eq!(e.column, Some(1));
    }

    #[test]
    #[should_panic(expected = "function name `exp` is reserved")]
    fn a_builtin_cannot_be_replaced() {
        Registry::new().register_function(Function {
            name: "exp",
            ..HYPOT
        });
    }
}
