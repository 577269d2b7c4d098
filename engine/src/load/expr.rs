//! Parameter expressions: parse once, evaluate against a scope of named numbers.
//!
//! Diagram files let any numeric field be an expression (`b1: 4*To + Td`), and transfer
//! functions are written as rational expressions in `s` (see [`crate::load::tf`], which evaluates the
//! same [`Expr`] tree over polynomials). The parser is a small hand-written recursive descent so
//! that every error can say exactly what is wrong and at which (1-based, in characters) column.
//!
//! Grammar, loosest binding first:
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          -- right-associative; 2^-1 = 0.5, -2^2 = -4
//! primary := number | name | name '(' [expr (',' expr)*] ')' | '(' expr ')'
//! ```
//! Numbers: `1`, `0.5`, `.5`, `1.`, `1e-7`, `2.5E+3`. Names: `[A-Za-z_][A-Za-z0-9_]*`.
//! There is no implicit multiplication (`2s` is an error that suggests `2*s`).
//!
//! The constants `pi` and `e` always mean π and Euler's number: they cannot be shadowed by a
//! scope value (rejecting such a parameter is the job of [`crate::load::params`]), because a file that
//! silently redefined `e` would change every expression that uses it.
//!
//! Functions come from a [`Functions`] table: the math functions of [`BUILTINS`] and the ones
//! the host registers, scalar ([`crate::Registry::register_function`]; the `blocksim` crate
//! registers the paper's tuning rules) or polynomial-valued
//! ([`crate::Registry::register_polynomial`], for transfer functions only; the paper's
//! `Niy`). The parser checks a call's name and argument count against the
//! table it is given; a scope carries the table its expressions were parsed with. Evaluation
//! may give NaN or infinity (`ln(-1)`, `1/0`): callers decide whether that is acceptable.

use std::sync::Arc;

use indexmap::IndexMap;

use crate::suggest::did_you_mean;

/// A parsed expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A numeric literal.
    Num(f64),
    /// A name: a scope value, a constant (`pi`, `e`), or in transfer functions `s`.
    Name(String),
    /// Unary minus.
    Neg(Box<Expr>),
    /// A binary operation.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// A function call (name, arguments); the parser has checked the name and argument count.
    Call(String, Vec<Expr>),
}

/// The binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`, right-associative
    Pow,
}

/// A parse or evaluation failure. `column` is 1-based in the expression text, when known.
///
/// Parse errors always have a column. [`Expr::eval`] has no source text, so its errors have
/// `column: None`; [`eval_str`] fills in the column of the offending name.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    /// What is wrong, in words, naming the offending token or name.
    pub message: String,
    /// 1-based character column in the expression text.
    pub column: Option<usize>,
}

impl std::fmt::Display for ExprError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.column {
            Some(c) => write!(f, "{} (at column {c})", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for ExprError {}

/// Named numbers an expression can refer to, and the functions it may call.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scope {
    /// The values, in definition order (kept so listings and suggestions are stable).
    pub values: IndexMap<String, f64>,
    /// The functions: the built-in math functions and what the host registered
    /// ([`crate::Registry::register_function`]). Shared, so a clone is cheap.
    functions: Functions,
}

impl Scope {
    /// An empty scope whose expressions may call `functions`.
    pub fn with_functions(functions: Functions) -> Scope {
        Scope {
            values: IndexMap::new(),
            functions,
        }
    }

    /// The value named `name`, if any.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.get(name).copied()
    }

    /// The functions expressions in this scope may call.
    pub fn functions(&self) -> &Functions {
        &self.functions
    }
}

/// How many arguments a function takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arity {
    /// Exactly this many.
    Exactly(usize),
    /// This many or more.
    AtLeast(usize),
    /// From the first to the second, both included.
    Between(usize, usize),
}

impl Arity {
    /// Whether `n` arguments are acceptable.
    pub fn accepts(self, n: usize) -> bool {
        match self {
            Arity::Exactly(k) => n == k,
            Arity::AtLeast(k) => n >= k,
            Arity::Between(lo, hi) => (lo..=hi).contains(&n),
        }
    }

    /// The accepted counts in words ("2", "at least 2", "1 to 3"), for messages and listings.
    pub fn describe(self) -> String {
        match self {
            Arity::Exactly(k) => k.to_string(),
            Arity::AtLeast(k) => format!("at least {k}"),
            Arity::Between(lo, hi) => format!("{lo} to {hi}"),
        }
    }
}

/// A numeric function callable from expressions: one of the built-in math functions, or one a
/// host registers with [`crate::Registry::register_function`] (the paper's tuning rules are
/// registered so by the `blocksim` crate).
#[derive(Clone, Copy, Debug)]
pub struct Function {
    /// The name used in expressions.
    pub name: &'static str,
    /// Accepted argument counts, checked when an expression is parsed (and again before `f`
    /// is called).
    pub arity: Arity,
    /// The arguments, as documentation (`"Ks, T"`; empty for none).
    pub args: &'static str,
    /// One line: what the value is.
    pub doc: &'static str,
    /// The function; receives an accepted number of arguments. `Err` is a message about the
    /// values (`"T = -1 must be positive"`): the caller adds the parameter, block and file.
    /// The value may be NaN or infinite; callers decide whether that is acceptable.
    pub f: fn(&[f64]) -> Result<f64, String>,
}

/// The built-in math functions, always available.
pub static BUILTINS: &[Function] = &[
    Function {
        name: "exp",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "e^x",
        f: |a| Ok(a[0].exp()),
    },
    Function {
        name: "ln",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "natural logarithm",
        f: |a| Ok(a[0].ln()),
    },
    Function {
        name: "log10",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "base-10 logarithm",
        f: |a| Ok(a[0].log10()),
    },
    Function {
        name: "sqrt",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "square root",
        f: |a| Ok(a[0].sqrt()),
    },
    Function {
        name: "sin",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "sine (radians)",
        f: |a| Ok(a[0].sin()),
    },
    Function {
        name: "cos",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "cosine (radians)",
        f: |a| Ok(a[0].cos()),
    },
    Function {
        name: "tan",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "tangent (radians)",
        f: |a| Ok(a[0].tan()),
    },
    Function {
        name: "abs",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "absolute value",
        f: |a| Ok(a[0].abs()),
    },
    Function {
        name: "sign",
        arity: Arity::Exactly(1),
        args: "x",
        doc: "1, -1, or x itself for 0, -0 and NaN",
        f: |a| {
            Ok(if a[0] > 0.0 {
                1.0
            } else if a[0] < 0.0 {
                -1.0
            } else {
                a[0] // 0, -0 or NaN
            })
        },
    },
    Function {
        name: "min",
        arity: Arity::AtLeast(2),
        args: "x1, x2, ...",
        doc: "the smallest argument",
        f: |a| Ok(a.iter().copied().fold(f64::INFINITY, f64::min)),
    },
    Function {
        name: "max",
        arity: Arity::AtLeast(2),
        args: "x1, x2, ...",
        doc: "the largest argument",
        f: |a| Ok(a.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
    },
];

/// A function whose value is a polynomial in `s`, callable only inside a transfer function
/// (a block's `tf:` field, [`crate::load::tf`]); a host registers it with
/// [`crate::Registry::register_polynomial`] (the paper's `Niy(n, To, Td)` is registered so by
/// the `blocksim` crate). Its arguments are constants (no `s`), like a scalar function's.
#[derive(Clone, Copy, Debug)]
pub struct PolynomialFunction {
    /// The name used in expressions.
    pub name: &'static str,
    /// Accepted argument counts, checked when an expression is parsed (and again before `f`
    /// is called).
    pub arity: Arity,
    /// The arguments, as documentation (`"n, To, Td"`).
    pub args: &'static str,
    /// One line: what the polynomial is.
    pub doc: &'static str,
    /// The function; receives an accepted number of arguments and returns the polynomial's
    /// coefficients in **ascending** powers of `s`: `[c0, c1, c2]` is `c0 + c1 s + c2 s^2`
    /// (the order of [`crate::load::tf::Poly`], not MATLAB's). An empty list is the zero
    /// polynomial; exact-zero top coefficients are dropped; a non-finite coefficient makes
    /// the transfer function an error naming it. `Err` is a message about the values, as for
    /// [`Function::f`].
    pub f: fn(&[f64]) -> Result<Vec<f64>, String>,
}

/// One function of a [`Functions`] table: scalar-valued or polynomial-valued.
#[derive(Clone, Copy, Debug)]
pub enum FunctionEntry {
    /// A function whose value is a number ([`Function`]).
    Scalar(Function),
    /// A function whose value is a polynomial in `s` ([`PolynomialFunction`]).
    Polynomial(PolynomialFunction),
}

impl FunctionEntry {
    /// The name used in expressions.
    pub fn name(&self) -> &'static str {
        match self {
            FunctionEntry::Scalar(f) => f.name,
            FunctionEntry::Polynomial(p) => p.name,
        }
    }

    /// The arguments, as documentation.
    pub fn args(&self) -> &'static str {
        match self {
            FunctionEntry::Scalar(f) => f.args,
            FunctionEntry::Polynomial(p) => p.args,
        }
    }

    /// One line: what the value is.
    pub fn doc(&self) -> &'static str {
        match self {
            FunctionEntry::Scalar(f) => f.doc,
            FunctionEntry::Polynomial(p) => p.doc,
        }
    }

    /// Accepted argument counts.
    pub fn arity(&self) -> Arity {
        match self {
            FunctionEntry::Scalar(f) => f.arity,
            FunctionEntry::Polynomial(p) => p.arity,
        }
    }

    /// Whether the value is a polynomial in `s` (only allowed in a transfer function).
    pub fn is_polynomial(&self) -> bool {
        matches!(self, FunctionEntry::Polynomial(_))
    }
}

/// The functions expressions may call: [`BUILTINS`], then the registered ones (scalar and
/// polynomial-valued, one namespace) in registration order. Shared behind an `Arc`: every
/// scope of a load holds the same table.
#[derive(Clone)]
pub struct Functions {
    table: Arc<IndexMap<&'static str, FunctionEntry>>,
}

impl Default for Functions {
    /// The built-in math functions only.
    fn default() -> Functions {
        Functions {
            table: Arc::new(
                BUILTINS
                    .iter()
                    .map(|f| (f.name, FunctionEntry::Scalar(*f)))
                    .collect(),
            ),
        }
    }
}

impl std::fmt::Debug for Functions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.table.keys()).finish()
    }
}

impl PartialEq for Functions {
    /// Two tables are equal when they have the same names in the same order (the functions
    /// themselves are code, which cannot be compared).
    fn eq(&self, other: &Functions) -> bool {
        Arc::ptr_eq(&self.table, &other.table) || self.table.keys().eq(other.table.keys())
    }
}

impl Functions {
    /// Add a scalar `function`, replacing a registered one (scalar or polynomial) of the same
    /// name.
    ///
    /// # Panics
    /// When the name is not an identifier, or is reserved: a built-in function, a constant,
    /// or `s`. That is a mistake in the host's code, not in a diagram, and a diagram calling
    /// the function would otherwise mean something else than the host intended.
    pub(crate) fn register(&mut self, function: Function) {
        self.insert(FunctionEntry::Scalar(function));
    }

    /// Add a polynomial-valued `function`, replacing a registered one (scalar or polynomial)
    /// of the same name.
    ///
    /// # Panics
    /// As [`Functions::register`].
    pub(crate) fn register_polynomial(&mut self, function: PolynomialFunction) {
        self.insert(FunctionEntry::Polynomial(function));
    }

    fn insert(&mut self, entry: FunctionEntry) {
        let name = entry.name();
        assert!(
            is_identifier(name),
            "function name `{name}` is not an identifier"
        );
        assert!(
            !BUILTINS.iter().any(|b| b.name == name) && constant(name).is_none() && name != "s",
            "function name `{name}` is reserved (a built-in function, a constant or `s`)"
        );
        Arc::make_mut(&mut self.table).insert(name, entry);
    }

    /// The scalar function named `name` (not a polynomial-valued one: see
    /// [`Functions::polynomial`]).
    pub fn get(&self, name: &str) -> Option<&Function> {
        match self.table.get(name)? {
            FunctionEntry::Scalar(f) => Some(f),
            FunctionEntry::Polynomial(_) => None,
        }
    }

    /// The polynomial-valued function named `name`.
    pub fn polynomial(&self, name: &str) -> Option<&PolynomialFunction> {
        match self.table.get(name)? {
            FunctionEntry::Polynomial(p) => Some(p),
            FunctionEntry::Scalar(_) => None,
        }
    }

    /// The function of any kind named `name`.
    pub fn entry(&self, name: &str) -> Option<&FunctionEntry> {
        self.table.get(name)
    }

    /// Every scalar function, built-ins first, then in registration order.
    pub fn iter(&self) -> impl Iterator<Item = &Function> {
        self.table.values().filter_map(|e| match e {
            FunctionEntry::Scalar(f) => Some(f),
            FunctionEntry::Polynomial(_) => None,
        })
    }

    /// Every function of either kind, built-ins first, then in registration order (what
    /// `blocksim blocks` lists).
    pub fn entries(&self) -> impl Iterator<Item = &FunctionEntry> {
        self.table.values()
    }

    /// The arity of any function known to expressions (scalar or polynomial-valued).
    pub fn arity(&self, name: &str) -> Option<Arity> {
        self.table.get(name).map(FunctionEntry::arity)
    }

    /// All function names (polynomial-valued ones included), for suggestions and for rejecting
    /// parameters that would collide.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.table.keys().copied()
    }

    /// Call a scalar function: `None` if there is no such scalar function, `Some(Err)` on a
    /// wrong argument count or values the function refuses, `Some(Ok(value))` otherwise (the
    /// value may be NaN or infinite).
    pub fn call(&self, name: &str, args: &[f64]) -> Option<Result<f64, String>> {
        let function = self.get(name)?;
        if !function.arity.accepts(args.len()) {
            return Some(Err(arity_message(name, function.arity, args.len())));
        }
        Some((function.f)(args))
    }

    /// Call a polynomial-valued function: `None` if there is no such function, `Some(Err)` on
    /// a wrong argument count or values the function refuses, `Some(Ok(coefficients))`
    /// otherwise, ascending powers of `s` (see [`PolynomialFunction::f`]).
    pub fn call_polynomial(&self, name: &str, args: &[f64]) -> Option<Result<Vec<f64>, String>> {
        let function = self.polynomial(name)?;
        if !function.arity.accepts(args.len()) {
            return Some(Err(arity_message(name, function.arity, args.len())));
        }
        Some((function.f)(args))
    }

    /// The message for a polynomial-valued function called where a number is needed.
    pub fn polynomial_message(name: &str) -> String {
        format!("{name}() gives a polynomial in s: it is only allowed in a transfer function")
    }

    /// "unknown function 'name'", with a hint or a near match among these functions.
    pub fn unknown_message(&self, name: &str) -> String {
        let mut msg = format!("unknown function '{name}'");
        if name == "log" {
            msg.push_str(" (use 'ln' for the natural logarithm, 'log10' for base 10)");
        } else {
            msg.push_str(&did_you_mean(name, self.names()));
        }
        msg
    }
}

/// The named constants; they cannot be shadowed.
pub static CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI), ("e", std::f64::consts::E)];

/// The value of a named constant (`pi`, `e`).
pub fn constant(name: &str) -> Option<f64> {
    CONSTANTS.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

fn arity_message(name: &str, arity: Arity, got: usize) -> String {
    format!(
        "wrong number of arguments to '{name}': expected {}, got {got}",
        arity.describe()
    )
}

/// Whether `name` is a plain identifier `[A-Za-z_][A-Za-z0-9_]*`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Nesting limit: protects the recursive parser from stack overflow on hostile input such as
/// ten thousand '('. Real parameter expressions nest a handful of levels.
const MAX_DEPTH: usize = 200;

/// Height limit of a parsed tree: every walk over it (evaluation, free names, transfer-function
/// algebra, drop) recurses once per level, and a flat `1+1+...+1` of 10^5 terms, a left-deep
/// chain of 10^5 levels, overflowed the stack (exit 134). A sum or product of N terms is N
/// levels; nothing written by hand comes near this.
pub const MAX_HEIGHT: usize = 500;

#[derive(Clone, Debug, PartialEq)]
enum TokKind {
    Num(f64),
    Ident(String),
    /// One of `+ - * / ^ ( ) ,`.
    Punct(char),
}

#[derive(Clone, Debug)]
struct Token {
    kind: TokKind,
    /// 1-based character column of the first character.
    col: usize,
    /// The source text, for messages.
    text: String,
}

fn err(message: impl Into<String>, column: usize) -> ExprError {
    ExprError {
        message: message.into(),
        column: Some(column),
    }
}

fn tokenize(src: &str) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i < chars.len() && chars[i] == '.' {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                } else {
                    let text: String = chars[start..j].iter().collect();
                    return Err(err(
                        format!("malformed number '{text}': the exponent needs digits (like 1e-3)"),
                        start + 1,
                    ));
                }
            }
            let text: String = chars[start..i].iter().collect();
            // The lexeme is digits, at most one '.', and a well-formed exponent: Rust's float
            // parser accepts all of these, so the fallback is unreachable in practice.
            let value = text
                .parse::<f64>()
                .map_err(|_| err(format!("malformed number '{text}'"), start + 1))?;
            toks.push(Token {
                kind: TokKind::Num(value),
                col: start + 1,
                text,
            });
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            let text: String = chars[start..i].iter().collect();
            toks.push(Token {
                kind: TokKind::Ident(text.clone()),
                col: start + 1,
                text,
            });
        } else if "+-*/^(),".contains(c) {
            toks.push(Token {
                kind: TokKind::Punct(c),
                col,
                text: c.to_string(),
            });
            i += 1;
        } else {
            let hint = match c {
                '=' => ": an expression is a value, not an assignment",
                '[' | '{' => ": use '(' for grouping",
                _ => "",
            };
            return Err(err(format!("unexpected character '{c}'{hint}"), col));
        }
    }
    Ok(toks)
}

struct Parser<'f> {
    /// The functions calls may name.
    functions: &'f Functions,
    toks: Vec<Token>,
    pos: usize,
    /// Column just past the end of the text, for "ends too early" errors.
    end_col: usize,
    depth: usize,
}

/// A parsed subtree and its height (a leaf is 1).
type Parsed = (Expr, usize);

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.pos)
    }

    fn peek_punct(&self) -> Option<char> {
        match self.peek() {
            Some(Token {
                kind: TokKind::Punct(c),
                ..
            }) => Some(*c),
            _ => None,
        }
    }

    fn prev_text(&self) -> Option<&str> {
        self.pos
            .checked_sub(1)
            .and_then(|p| self.toks.get(p))
            .map(|t| t.text.as_str())
    }

    /// `op(lhs, rhs)`, refused when the tree would get taller than [`MAX_HEIGHT`]; `col` is
    /// the operator's column.
    fn binary(&self, op: BinOp, lhs: Parsed, rhs: Parsed, col: usize) -> Result<Parsed, ExprError> {
        let height = 1 + lhs.1.max(rhs.1);
        if height > MAX_HEIGHT {
            return Err(err(
                format!("expression too long: more than {MAX_HEIGHT} operations in one chain (a sum or product of N terms is N levels); split it into several parameters"),
                col,
            ));
        }
        Ok((Expr::Binary(op, Box::new(lhs.0), Box::new(rhs.0)), height))
    }

    fn op_col(&self) -> usize {
        self.peek().map_or(self.end_col, |t| t.col)
    }

    fn expr(&mut self) -> Result<Parsed, ExprError> {
        let mut lhs = self.term()?;
        while let Some(c @ ('+' | '-')) = self.peek_punct() {
            let col = self.op_col();
            self.pos += 1;
            let rhs = self.term()?;
            let op = if c == '+' { BinOp::Add } else { BinOp::Sub };
            lhs = self.binary(op, lhs, rhs, col)?;
        }
        Ok(lhs)
    }

    fn term(&mut self) -> Result<Parsed, ExprError> {
        let mut lhs = self.unary()?;
        while let Some(c @ ('*' | '/')) = self.peek_punct() {
            let col = self.op_col();
            self.pos += 1;
            let rhs = self.unary()?;
            let op = if c == '*' { BinOp::Mul } else { BinOp::Div };
            lhs = self.binary(op, lhs, rhs, col)?;
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Parsed, ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let col = self.peek().map_or(self.end_col, |t| t.col);
            return Err(err(
                format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
                col,
            ));
        }
        let result = match self.peek_punct() {
            Some('-') => {
                self.pos += 1;
                self.unary().map(|(e, h)| (Expr::Neg(Box::new(e)), h + 1))
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        };
        self.depth -= 1;
        result
    }

    fn power(&mut self) -> Result<Parsed, ExprError> {
        let base = self.primary()?;
        if self.peek_punct() == Some('^') {
            let col = self.op_col();
            self.pos += 1;
            // The exponent is a `unary`, which recurses back into `power`: right-associative,
            // and `2^-1` works without parentheses.
            let exp = self.unary()?;
            return self.binary(BinOp::Pow, base, exp, col);
        }
        Ok(base)
    }

    fn expected_operand(&self) -> ExprError {
        match self.peek() {
            None => {
                let msg = match self.prev_text() {
                    Some(p) => {
                        format!("expression ends after '{p}': expected a number, a name or '('")
                    }
                    None => "empty expression".to_string(),
                };
                err(msg, self.end_col)
            }
            Some(t) => match &t.kind {
                TokKind::Punct(')') => err("unexpected ')'", t.col),
                TokKind::Punct(c) => err(
                    format!("unexpected '{c}': expected a number, a name or '('"),
                    t.col,
                ),
                // primary() handles numbers and names itself.
                _ => err(format!("unexpected '{}'", t.text), t.col),
            },
        }
    }

    fn primary(&mut self) -> Result<Parsed, ExprError> {
        let Some(tok) = self.peek().cloned() else {
            return Err(self.expected_operand());
        };
        match tok.kind {
            TokKind::Num(v) => {
                self.pos += 1;
                Ok((Expr::Num(v), 1))
            }
            TokKind::Ident(name) => {
                self.pos += 1;
                if self.peek_punct() == Some('(') {
                    let open_col = self.peek().map_or(self.end_col, |t| t.col);
                    self.pos += 1;
                    self.call(name, tok.col, open_col)
                } else if self.functions.arity(&name).is_some() {
                    Err(err(
                        format!("'{name}' is a function: call it as '{name}(...)'"),
                        tok.col,
                    ))
                } else {
                    Ok((Expr::Name(name), 1))
                }
            }
            TokKind::Punct('(') => {
                self.pos += 1;
                let inner = self.expr()?;
                self.close_paren(tok.col, None)?;
                Ok(inner)
            }
            TokKind::Punct(_) => Err(self.expected_operand()),
        }
    }

    /// Consume the ')' matching the '(' at `open_col`, or explain what is there instead.
    fn close_paren(&mut self, open_col: usize, call: Option<&str>) -> Result<(), ExprError> {
        match self.peek() {
            Some(Token {
                kind: TokKind::Punct(')'),
                ..
            }) => {
                self.pos += 1;
                Ok(())
            }
            None => Err(err(
                format!("missing ')' to close the '(' at column {open_col}"),
                self.end_col,
            )),
            Some(t) => {
                let msg = match call {
                    Some(f) => format!(
                        "expected ',' or ')' in the call to '{f}', found '{}'",
                        t.text
                    ),
                    None => format!(
                        "expected ')' to close the '(' at column {open_col}, found '{}'",
                        t.text
                    ),
                };
                Err(err(msg, t.col))
            }
        }
    }

    fn call(
        &mut self,
        name: String,
        name_col: usize,
        open_col: usize,
    ) -> Result<Parsed, ExprError> {
        let Some(arity) = self.functions.arity(&name) else {
            return Err(err(self.functions.unknown_message(&name), name_col));
        };
        let mut args = Vec::new();
        let mut height = 1;
        if self.peek_punct() != Some(')') {
            loop {
                let (arg, h) = self.expr()?;
                if h + 1 > MAX_HEIGHT {
                    return Err(err(
                        format!("expression too long: more than {MAX_HEIGHT} operations in one chain; split it into several parameters"),
                        name_col,
                    ));
                }
                height = height.max(h + 1);
                args.push(arg);
                if self.peek_punct() == Some(',') {
                    self.pos += 1;
                } else {
                    break;
                }
            }
        }
        self.close_paren(open_col, Some(&name))?;
        if !arity.accepts(args.len()) {
            return Err(err(arity_message(&name, arity, args.len()), name_col));
        }
        Ok((Expr::Call(name, args), height))
    }
}

/// Parse an expression whose calls may name `functions` (a scope's: [`Scope::functions`]).
/// Never panics; every error has a 1-based column.
pub fn parse(src: &str, functions: &Functions) -> Result<Expr, ExprError> {
    let toks = tokenize(src)?;
    let end_col = src.chars().count() + 1;
    let mut p = Parser {
        functions,
        toks,
        pos: 0,
        end_col,
        depth: 0,
    };
    let (e, _height) = p.expr()?;
    if let Some(t) = p.peek() {
        let msg = match (&t.kind, p.prev_text()) {
            (TokKind::Punct(')'), _) => "unexpected ')' (no matching '(')".to_string(),
            (TokKind::Punct(','), _) => "unexpected ',' outside a function call".to_string(),
            (_, Some(prev)) => format!(
                "missing operator between '{prev}' and '{}' (write '{prev}*{}' for a product)",
                t.text, t.text
            ),
            (_, None) => format!("unexpected '{}'", t.text),
        };
        return Err(err(msg, t.col));
    }
    Ok(e)
}

/// Parse and evaluate in one go; evaluation errors get the column of the offending name.
pub fn eval_str(src: &str, scope: &Scope) -> Result<f64, ExprError> {
    let e = parse(src, scope.functions())?;
    e.eval_inner(scope, 0).map_err(|f| f.into_error(Some(src)))
}

/// An evaluation failure before it is given a column: `subject` is the name (variable or
/// function) the message is about, used to find the column when the source text is known.
#[derive(Debug)]
pub(crate) struct EvalFail {
    pub(crate) message: String,
    pub(crate) subject: Option<String>,
}

impl EvalFail {
    pub(crate) fn new(message: impl Into<String>, subject: Option<&str>) -> Self {
        EvalFail {
            message: message.into(),
            subject: subject.map(str::to_string),
        }
    }

    /// Convert to the public error, locating the subject's first occurrence in `src`.
    pub(crate) fn into_error(self, src: Option<&str>) -> ExprError {
        let column = match (src, &self.subject) {
            (Some(src), Some(name)) => locate_name(src, name),
            _ => None,
        };
        ExprError {
            message: self.message,
            column,
        }
    }
}

/// The 1-based column of the first occurrence of the identifier `name` in `src`, if any.
pub fn locate_name(src: &str, name: &str) -> Option<usize> {
    tokenize(src)
        .ok()?
        .into_iter()
        .find(|t| matches!(&t.kind, TokKind::Ident(n) if n == name))
        .map(|t| t.col)
}

fn unknown_name(name: &str, scope: &Scope) -> EvalFail {
    EvalFail::new(
        format!(
            "unknown name '{name}'{}",
            did_you_mean(name, scope.values.keys().map(String::as_str))
        ),
        Some(name),
    )
}

impl Expr {
    /// Free names the expression refers to (not functions, not the constants `pi`, `e`).
    ///
    /// Appends to `out` in order of first appearance, skipping names already in `out`.
    pub fn names(&self, out: &mut Vec<String>) {
        // A set beside the list: `max(a0, ..., a99999)` took 12 s with `out.contains`.
        let mut seen: std::collections::HashSet<String> = out.iter().cloned().collect();
        self.collect_names(out, &mut seen);
    }

    fn collect_names(&self, out: &mut Vec<String>, seen: &mut std::collections::HashSet<String>) {
        match self {
            Expr::Num(_) => {}
            Expr::Name(n) => {
                if constant(n).is_none() && seen.insert(n.clone()) {
                    out.push(n.clone());
                }
            }
            Expr::Neg(a) => a.collect_names(out, seen),
            Expr::Binary(_, a, b) => {
                a.collect_names(out, seen);
                b.collect_names(out, seen);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.collect_names(out, seen)),
        }
    }

    /// Evaluate against `scope`. Errors have no column (see [`eval_str`] for that).
    /// The result may be NaN or infinite.
    pub fn eval(&self, scope: &Scope) -> Result<f64, ExprError> {
        self.eval_inner(scope, 0).map_err(|f| f.into_error(None))
    }

    fn eval_inner(&self, scope: &Scope, depth: usize) -> Result<f64, EvalFail> {
        // Parsed trees are bounded by MAX_DEPTH; this guards hand-built ones.
        if depth > 4 * MAX_DEPTH {
            return Err(EvalFail::new("expression nested too deeply", None));
        }
        Ok(match self {
            Expr::Num(v) => *v,
            Expr::Name(n) => match constant(n) {
                Some(v) => v,
                None => scope.get(n).ok_or_else(|| unknown_name(n, scope))?,
            },
            Expr::Neg(a) => -a.eval_inner(scope, depth + 1)?,
            Expr::Binary(op, a, b) => {
                let x = a.eval_inner(scope, depth + 1)?;
                let y = b.eval_inner(scope, depth + 1)?;
                match op {
                    BinOp::Add => x + y,
                    BinOp::Sub => x - y,
                    BinOp::Mul => x * y,
                    BinOp::Div => x / y,
                    BinOp::Pow => x.powf(y),
                }
            }
            Expr::Call(name, args) => {
                let vals = args
                    .iter()
                    .map(|a| a.eval_inner(scope, depth + 1))
                    .collect::<Result<Vec<_>, _>>()?;
                match scope.functions.call(name, &vals) {
                    Some(r) => r.map_err(|m| EvalFail::new(m, Some(name)))?,
                    None if scope.functions.polynomial(name).is_some() => {
                        return Err(EvalFail::new(
                            Functions::polynomial_message(name),
                            Some(name),
                        ))
                    }
                    None => {
                        return Err(EvalFail::new(
                            scope.functions.unknown_message(name),
                            Some(name),
                        ))
                    }
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scope(pairs: &[(&str, f64)]) -> Scope {
        Scope {
            values: pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
            ..Scope::default()
        }
    }

    fn ev(src: &str) -> f64 {
        eval_str(
            src,
            &scope(&[("Km", 2.0), ("Ks", 3.0), ("To", 0.8), ("Td", 0.4)]),
        )
        .unwrap_or_else(|e| panic!("{src}: {e}"))
    }

    fn perr(src: &str) -> ExprError {
        match parse(src, &Functions::default()) {
            Ok(e) => panic!("{src} parsed as {e:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn numbers() {
        assert_eq!(ev("1"), 1.0);
        assert_eq!(ev("0.5"), 0.5);
        assert_eq!(ev(".5"), 0.5);
        assert_eq!(ev("1."), 1.0);
        assert_eq!(ev("1e-7"), 1e-7);
        assert_eq!(ev("2.5E+3"), 2500.0);
        assert_eq!(ev("3e2"), 300.0);
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(ev("-2^2"), -4.0);
        assert_eq!(ev("2^-1"), 0.5);
        assert_eq!(ev("2^3^2"), 512.0); // right-assoc: 2^(3^2)
        assert_eq!(ev("(2^3)^2"), 64.0);
        assert_eq!(ev("1 + 2*3"), 7.0);
        assert_eq!(ev("8/4/2"), 1.0); // left-assoc
        assert_eq!(ev("10-4-3"), 3.0);
        assert_eq!(ev("-(1+2)*+3"), -9.0);
        assert_eq!(ev("--2"), 2.0);
        assert_eq!(ev("2*-3"), -6.0);
        assert_eq!(ev("4*To + Td"), 4.0 * 0.8 + 0.4);
        assert_eq!(ev("Km*Ks^2"), 18.0);
    }

    #[test]
    fn functions_and_constants() {
        assert_eq!(ev("exp(0)"), 1.0);
        assert_eq!(ev("ln(e)"), 1.0);
        assert_eq!(ev("log10(1000)"), 3.0);
        assert_eq!(ev("sqrt(16)"), 4.0);
        assert_eq!(ev("sin(0) + cos(0)"), 1.0);
        assert_eq!(ev("tan(0)"), 0.0);
        assert_eq!(ev("abs(-3)"), 3.0);
        assert_eq!(ev("min(3, 1, 2)"), 1.0);
        assert_eq!(ev("max(3, Km)"), 3.0);
        assert_eq!(ev("pi"), std::f64::consts::PI);
        assert_eq!(ev("1/(e*Ks*Td)"), 1.0 / (std::f64::consts::E * 3.0 * 0.4));
        // Constants cannot be shadowed by the scope.
        assert_eq!(
            eval_str("e", &scope(&[("e", 5.0)])).unwrap(),
            std::f64::consts::E
        );
        // Non-finite results are allowed here.
        assert!(ev("ln(-1)").is_nan());
        assert_eq!(ev("1/0"), f64::INFINITY);
        assert_eq!(Functions::default().call("max", &[1.0, 5.0]), Some(Ok(5.0)));
        assert!(Functions::default().call("nope", &[]).is_none());
        assert!(matches!(
            Functions::default().call("exp", &[1.0, 2.0]),
            Some(Err(_))
        ));
    }

    #[test]
    fn parse_errors_name_problem_and_column() {
        let e = perr("(1+2))");
        assert_eq!(e.column, Some(6));
        assert!(e.message.contains("unexpected ')'"), "{}", e.message);

        let e = perr("sqr(2)");
        assert_eq!(e.message, "unknown function 'sqr' (did you mean 'sqrt'?)");
        assert_eq!(e.column, Some(1));

        let e = perr("1 + exp(1, 2)");
        assert_eq!(
            e.message,
            "wrong number of arguments to 'exp': expected 1, got 2"
        );
        assert_eq!(e.column, Some(5));

        let e = perr("min(1)");
        assert_eq!(
            e.message,
            "wrong number of arguments to 'min': expected at least 2, got 1"
        );

        let e = perr("(1 + 2");
        assert!(e.message.contains("missing ')'"), "{}", e.message);
        assert_eq!(e.column, Some(7));

        let e = perr("1 +");
        assert!(e.message.contains("ends after '+'"), "{}", e.message);
        assert_eq!(e.column, Some(4));

        let e = perr("");
        assert_eq!(e.message, "empty expression");
        assert_eq!(e.column, Some(1));

        let e = perr("2s");
        assert!(e.message.contains("'2*s'"), "{}", e.message);
        assert_eq!(e.column, Some(2));

        let e = perr("1 * * 2");
        assert_eq!(e.column, Some(5));
        assert!(e.message.starts_with("unexpected '*'"), "{}", e.message);

        let e = perr("1e+");
        assert!(
            e.message.contains("malformed number '1e+'"),
            "{}",
            e.message
        );

        let e = perr("a # b");
        assert_eq!(e.message, "unexpected character '#'");
        assert_eq!(e.column, Some(3));

        let e = perr("sqrt + 1");
        assert!(e.message.contains("is a function"), "{}", e.message);

        let e = perr("log(2)");
        assert!(e.message.contains("'ln'"), "{}", e.message);

        let e = perr("1, 2");
        assert!(e.message.contains("','"), "{}", e.message);

        let e = perr("max(1 2)");
        assert!(e.message.contains("call to 'max'"), "{}", e.message);

        // Columns count characters, not bytes.
        let e = perr("µ + )");
        assert_eq!(e.column, Some(1));

        let deep = "(".repeat(10_000) + "1" + &")".repeat(10_000);
        assert!(perr(&deep).message.contains("nested too deeply"));
        assert!(perr(&"-".repeat(10_000))
            .message
            .contains("nested too deeply"));
    }

    #[test]
    fn eval_errors() {
        let s = scope(&[("Km", 1.0), ("Ks", 1.0)]);
        let e = eval_str("2*Kx + 1", &s).unwrap_err();
        assert_eq!(e.message, "unknown name 'Kx' (did you mean 'Km' or 'Ks'?)");
        assert_eq!(e.column, Some(3));
        let e = parse("Kx", s.functions()).unwrap().eval(&s).unwrap_err();
        assert_eq!(e.column, None);
        // A polynomial-valued function parses (name and arity are known) but has no number.
        let mut functions = Functions::default();
        functions.register_polynomial(LAG);
        let s = Scope::with_functions(functions);
        let e = eval_str("1 + lag(2, 1)", &s).unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.column),
            (
                "lag() gives a polynomial in s: it is only allowed in a transfer function",
                Some(5)
            )
        );
        let e = eval_str("lag(2)", &s).unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.column),
            (
                "wrong number of arguments to 'lag': expected 2, got 1",
                Some(1)
            )
        );
    }

    /// A polynomial a host might register: `lag(T, n) = (1 + T s)^n`, ascending coefficients
    /// `C(n, k) T^k`.
    const LAG: PolynomialFunction = PolynomialFunction {
        name: "lag",
        arity: Arity::Exactly(2),
        args: "T, n",
        doc: "(1 + T s)^n",
        f: |a| {
            let (t, n) = (a[0], a[1]);
            if !(n.fract() == 0.0 && (0.0..=10.0).contains(&n)) {
                return Err(format!("`lag`: n = {n} must be an integer from 0 to 10"));
            }
            let mut c = vec![1.0];
            for _ in 0..n as usize {
                let mut next = vec![0.0; c.len() + 1];
                for (k, ck) in c.iter().enumerate() {
                    next[k] += ck;
                    next[k + 1] += ck * t;
                }
                c = next;
            }
            Ok(c)
        },
    };

    #[test]
    fn polynomial_functions_share_the_namespace() {
        let mut functions = Functions::default();
        functions.register_polynomial(LAG);
        assert!(functions.get("lag").is_none());
        assert_eq!(functions.arity("lag"), Some(Arity::Exactly(2)));
        // (1 + 2 s)^2 = 1 + 4 s + 4 s^2.
        assert_eq!(
            functions.call_polynomial("lag", &[2.0, 2.0]),
            Some(Ok(vec![1.0, 4.0, 4.0]))
        );
        assert!(functions.call("lag", &[2.0, 2.0]).is_none());
        assert!(functions.names().any(|n| n == "lag"));
        let listed: Vec<(&str, bool)> = functions
            .entries()
            .map(|e| (e.name(), e.is_polynomial()))
            .collect();
        assert_eq!(listed.len(), BUILTINS.len() + 1);
        assert_eq!(listed.last(), Some(&("lag", true)));
        // A scalar registration of the same name replaces it, keeping its place.
        functions.register(Function {
            name: "lag",
            arity: Arity::Exactly(1),
            args: "x",
            doc: "x",
            f: |a| Ok(a[0]),
        });
        assert!(functions.polynomial("lag").is_none());
        assert_eq!(functions.call("lag", &[3.0]), Some(Ok(3.0)));
        assert_eq!(functions.entries().count(), BUILTINS.len() + 1);
        // Without the registration it is an unknown function (no built-in is within the
        // suggestion distance of 1 for a three-letter name: `ln` and `tan` are 2 away).
        let e = parse("lag(1, 2)", &Functions::default()).unwrap_err();
        assert_eq!(e.message, "unknown function 'lag'");
    }

    #[test]
    fn free_names() {
        let mut v = Vec::new();
        parse(
            "Km*exp(-Td*s)/(1+To*s)^2 + pi*e + Km",
            &Functions::default(),
        )
        .unwrap()
        .names(&mut v);
        assert_eq!(v, vec!["Km", "Td", "s", "To"]);
    }

    #[test]
    fn identifiers() {
        assert!(is_identifier("b_1"));
        assert!(is_identifier("_x"));
        assert!(!is_identifier("1x"));
        assert!(!is_identifier("a b"));
        assert!(!is_identifier(""));
    }

    proptest! {
        #[test]
        fn parser_never_panics(src in "\\PC{0,40}") {
            let _ = parse(&src, &Functions::default()).map(|e| e.eval(&Scope::default()));
        }

        #[test]
        fn parser_never_panics_on_expression_alphabet(src in "[-+*/^(),.eE0-9a-z _]{0,60}") {
            let _ = eval_str(&src, &scope(&[("a", 1.0), ("b", 2.0)]));
        }

        #[test]
        fn distributive_to_rounding(a in -1e3..1e3f64, b in -1e3..1e3f64, c in -1e3..1e3f64) {
            let s = scope(&[("a", a), ("b", b), ("c", c)]);
            let lhs = eval_str("a*(b+c)", &s).unwrap();
            let rhs = eval_str("a*b+a*c", &s).unwrap();
            // Each side rounds at most 2 times; the error is relative to |a|(|b|+|c|), not to
            // the (possibly cancelled) result.
            let scale = a.abs() * (b.abs() + c.abs());
            prop_assert!((lhs - rhs).abs() <= 4.0 * f64::EPSILON * scale, "{lhs} vs {rhs}");
        }
    }
}
