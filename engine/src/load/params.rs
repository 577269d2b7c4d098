//! Evaluation of a diagram file's `params:` section.
//!
//! Parameters are numbers or expression strings that may refer to each other in any order
//! (`b1: 4*To + Td` may come before `To`), so they are evaluated in dependency order, and the
//! usual mistakes (a typo in a name, a cycle, a value of the wrong kind) are reported with the
//! parameter's name, near matches and the cycle spelled out, before any block is built.
//!
//! Scoping rules (decided here, used by the loader):
//! - The file's `params:` are the **defaults**. `overrides` (from `--set Km=0.8`, or from a
//!   parent diagram's `params:` for a subsystem) **replace** a param's definition; the override
//!   text is an expression evaluated exactly like the definition it replaces, i.e. it may refer
//!   to the file's other params. Overriding a name that is not a param of the file is an error
//!   (with near matches); when a name is overridden twice, the last one wins (command-line
//!   convention).
//! - `outer` holds names visible to every expression of the file as a fallback: a param of the
//!   file shadows an outer name of the same name. For a subsystem whose parent passes a value
//!   computed in its own scope (e.g. `To: To`), the parent should evaluate it first and pass the
//!   number (`format!("{x}")` round-trips exactly), since `To: To` evaluated in the file's own
//!   scope is a self-reference and reported as a cycle.
//! - The result holds the file's params in file order, followed by the outer names it does not
//!   shadow, so block fields see exactly the names that param expressions saw.
//! - Names that can never be referenced, or would be confusing, are rejected as param names:
//!   non-identifiers, the constants `pi` and `e` (they cannot be shadowed, see [`crate::load::expr`]),
//!   function names, and `s` (the Laplace variable in transfer functions).
//! - A param whose value is NaN or infinite is an error (nothing downstream can use it).

use indexmap::IndexMap;

use crate::load::expr::{self, Expr, Functions, Scope};
use crate::load::spec::Value;
use crate::suggest::did_you_mean;

/// A problem with one parameter. The loader adds the file and line.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ParamError {
    /// The parameter the problem is about (for an unknown override: the overridden name).
    pub param: String,
    /// What is wrong, in words.
    pub message: String,
    /// 1-based column in the parameter's expression text, when the problem has one.
    pub column: Option<usize>,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "parameter '{}': {}", self.param, self.message)?;
        if let Some(c) = self.column {
            write!(f, " (at column {c} of its expression)")?;
        }
        Ok(())
    }
}

impl std::error::Error for ParamError {}

fn fail(param: &str, message: impl Into<String>, column: Option<usize>) -> ParamError {
    ParamError {
        param: param.to_string(),
        message: message.into(),
        column,
    }
}

/// One parameter's effective definition.
enum Def {
    Number(f64),
    /// Parsed expression and its text (for columns); `overridden` for messages.
    Expr {
        expr: Expr,
        text: String,
        overridden: bool,
    },
}

fn check_name(name: &str, functions: &Functions) -> Result<(), ParamError> {
    let problem = if !expr::is_identifier(name) {
        "is not a valid name: use letters, digits and '_', starting with a letter or '_'"
            .to_string()
    } else if expr::constant(name).is_some() {
        format!("would shadow the constant '{name}', which always means its usual value: rename the parameter")
    } else if functions.arity(name).is_some() {
        format!("'{name}' is the name of a function: rename the parameter")
    } else if name == "s" {
        "'s' is reserved for the Laplace variable of transfer functions: rename the parameter"
            .to_string()
    } else {
        return Ok(());
    };
    Err(fail(name, problem, None))
}

fn parse_def(
    name: &str,
    text: &str,
    overridden: bool,
    functions: &Functions,
) -> Result<Def, ParamError> {
    match expr::parse(text, functions) {
        Ok(expr) => Ok(Def::Expr {
            expr,
            text: text.to_string(),
            overridden,
        }),
        Err(e) => {
            let message = if overridden {
                format!(
                    "in the override '{name}={}': {}",
                    crate::error::quote(text),
                    e.message
                )
            } else {
                e.message
            };
            Err(fail(name, message, e.column))
        }
    }
}

/// The definition of a parameter: the value itself, or the `value:` of the long form
/// `{value: EXPR, range: [lo, hi]}` (the range is for hosts that offer the parameter as a
/// knob, `blocksim view`'s sliders; the run ignores it, but a malformed one is an error).
fn definition<'a>(name: &str, value: &'a Value) -> Result<&'a Value, ParamError> {
    let Value::Map(fields) = value else {
        return Ok(value);
    };
    if let Some(key) = fields.keys().find(|k| *k != "value" && *k != "range") {
        return Err(fail(
            name,
            format!(
                "unknown field `{key}` in the long form; expected {{value: EXPR, range: [lo, hi]}}"
            ),
            None,
        ));
    }
    declared_range(name, value)?;
    fields.get("value").ok_or_else(|| {
        fail(
            name,
            "the long form needs a `value:`, e.g. {value: 0.5, range: [0, 1]}",
            None,
        )
    })
}

/// The `range: [lo, hi]` of a parameter written in the long form (`None` for a plain value or
/// a long form without one); an error unless it is two finite numbers with lo < hi.
pub(crate) fn declared_range(name: &str, value: &Value) -> Result<Option<[f64; 2]>, ParamError> {
    let Value::Map(fields) = value else {
        return Ok(None);
    };
    match fields.get("range") {
        None => Ok(None),
        Some(Value::List(items)) => match items.as_slice() {
            [Value::Number(lo), Value::Number(hi)]
                if lo.is_finite() && hi.is_finite() && lo < hi =>
            {
                Ok(Some([*lo, *hi]))
            }
            _ => Err(fail(
                name,
                "`range:` must be two finite numbers [lo, hi] with lo < hi, e.g. range: [0, 1]",
                None,
            )),
        },
        Some(other) => Err(fail(
            name,
            format!(
                "`range:` must be a list [lo, hi] of two numbers, found {}",
                other.kind()
            ),
            None,
        )),
    }
}

/// Evaluate a file's params with `overrides` replacing definitions and `outer` as the fallback
/// scope (see the module doc for the rules). The result keeps file order, then unshadowed
/// outer names.
pub(crate) fn evaluate(
    params: &IndexMap<String, Value>,
    overrides: &[(String, String)],
    outer: &Scope,
) -> Result<Scope, ParamError> {
    for name in params.keys() {
        check_name(name, outer.functions())?;
    }
    let mut replaced: IndexMap<&str, &str> = IndexMap::new();
    for (name, text) in overrides {
        if !params.contains_key(name) {
            let msg = format!(
                "not a parameter of this file, so it cannot be overridden{}",
                did_you_mean(name, params.keys().map(String::as_str))
            );
            return Err(fail(name, msg, None));
        }
        replaced.insert(name, text);
    }

    // Effective definitions, in file order. A file default that is overridden is still checked
    // for kind and syntax: it is a bug in the file even if this run does not use it.
    let mut defs = Vec::with_capacity(params.len());
    for (name, value) in params {
        let default = match definition(name, value)? {
            Value::Number(v) => Def::Number(*v),
            Value::Text(t) => parse_def(name, t, false, outer.functions())?,
            other => {
                return Err(fail(
                    name,
                    format!(
                        "a parameter must be a number, an expression string or {{value: ..., range: [lo, hi]}}, found {}",
                        other.kind()
                    ),
                    None,
                ))
            }
        };
        defs.push(match replaced.get(name.as_str()) {
            Some(text) => parse_def(name, text, true, outer.functions())?,
            None => default,
        });
    }

    // Dependencies on other params; unknown names are reported here, before evaluating.
    let names: Vec<&str> = params.keys().map(String::as_str).collect();
    let mut deps: Vec<Vec<usize>> = Vec::with_capacity(defs.len());
    for (i, def) in defs.iter().enumerate() {
        let mut d = Vec::new();
        if let Def::Expr {
            expr,
            text,
            overridden,
        } = def
        {
            let mut used = Vec::new();
            expr.names(&mut used);
            for u in &used {
                if let Some(j) = params.get_index_of(u.as_str()) {
                    d.push(j);
                } else if outer.get(u).is_none() {
                    let cands = names
                        .iter()
                        .copied()
                        .chain(outer.values.keys().map(String::as_str));
                    let mut msg = format!("unknown name '{u}'{}", did_you_mean(u, cands));
                    if *overridden {
                        msg = format!(
                            "in the override '{}={}': {msg}",
                            names[i],
                            crate::error::quote(text)
                        );
                    }
                    return Err(fail(names[i], msg, expr::locate_name(text, u)));
                }
            }
        }
        deps.push(d);
    }

    let order = dependency_order(&deps).map_err(|cycle| {
        let path: Vec<&str> = cycle.iter().map(|&k| names[k]).collect();
        fail(
            names[cycle[0]],
            format!("cycle in parameter definitions: {}", path.join(" -> ")),
            None,
        )
    })?;

    // Evaluate: a working scope of outer names overlaid with params as they are computed.
    let mut work = outer.clone();
    let mut values = vec![0.0; defs.len()];
    for i in order {
        let v = match &defs[i] {
            Def::Number(v) => *v,
            // Parsing already succeeded and names were checked, so an error here is rare
            // (e.g. a polynomial-valued function such as the paper's Niy() used outside a
            // transfer function). Re-parsing the short text is
            // cheaper than threading columns through the tree.
            Def::Expr { text, .. } => {
                expr::eval_str(text, &work).map_err(|e| fail(names[i], e.message, e.column))?
            }
        };
        if !v.is_finite() {
            let origin = match &defs[i] {
                Def::Number(_) => String::new(),
                Def::Expr { text, .. } => format!(" ('{}')", crate::error::quote(text)),
            };
            return Err(fail(
                names[i],
                format!("evaluates to {v}{origin}: a parameter must be a finite number"),
                None,
            ));
        }
        values[i] = v;
        work.values.insert(names[i].to_string(), v);
    }

    let mut result = Scope::with_functions(outer.functions().clone());
    for (name, v) in names.iter().zip(&values) {
        result.values.insert(name.to_string(), *v);
    }
    for (name, v) in &outer.values {
        if !result.values.contains_key(name) {
            result.values.insert(name.clone(), *v);
        }
    }
    Ok(result)
}

/// A topological order of `deps` (each node after the nodes it depends on), visiting roots in
/// index order; or the first cycle found, as node indices `[a, b, ..., a]`.
///
/// Iterative, so a long chain of params cannot overflow the stack.
fn dependency_order(deps: &[Vec<usize>]) -> Result<Vec<usize>, Vec<usize>> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        New,
        OnStack,
        Done,
    }
    let mut state = vec![State::New; deps.len()];
    let mut order = Vec::with_capacity(deps.len());
    for root in 0..deps.len() {
        if state[root] != State::New {
            continue;
        }
        state[root] = State::OnStack;
        // (node, index of the next dependency to visit)
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        while let Some(top) = stack.last_mut() {
            let (v, next) = *top;
            if let Some(&w) = deps[v].get(next) {
                top.1 += 1;
                match state[w] {
                    State::New => {
                        state[w] = State::OnStack;
                        stack.push((w, 0));
                    }
                    State::OnStack => {
                        // w is on the stack: the cycle is w ... v, back to w.
                        let start = stack.iter().position(|&(n, _)| n == w).unwrap_or(0);
                        let mut cycle: Vec<usize> =
                            stack[start..].iter().map(|&(n, _)| n).collect();
                        cycle.push(w);
                        return Err(cycle);
                    }
                    State::Done => {}
                }
            } else {
                state[v] = State::Done;
                order.push(v);
                stack.pop();
            }
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(pairs: &[(&str, Value)]) -> IndexMap<String, Value> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect()
    }

    fn t(s: &str) -> Value {
        Value::Text(s.to_string())
    }

    fn n(x: f64) -> Value {
        Value::Number(x)
    }

    fn ov(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    fn keys(s: &Scope) -> Vec<&str> {
        s.values.keys().map(String::as_str).collect()
    }

    #[test]
    fn fig3_params_in_dependency_order() {
        // b1 and Km refer to params defined later in the file.
        let p = params(&[
            ("b1", t("4*To + Td")),
            ("Km", t("Ks")),
            ("Ks", n(1.0)),
            ("Td", n(0.4)),
            ("To", t("0.8")),
        ]);
        let s = evaluate(&p, &[], &Scope::default()).unwrap();
        assert_eq!(keys(&s), vec!["b1", "Km", "Ks", "Td", "To"]);
        assert_eq!(s.get("b1"), Some(4.0 * 0.8 + 0.4));
        assert_eq!(s.get("Km"), Some(1.0));
    }

    #[test]
    fn overrides_replace_defaults() {
        let p = params(&[("Ks", n(1.0)), ("Km", t("Ks")), ("Td", n(0.4))]);
        let s = evaluate(&p, &ov(&[("Km", "0.8")]), &Scope::default()).unwrap();
        assert_eq!(s.get("Km"), Some(0.8));
        // An override may refer to the file's other params; the last of two wins.
        let s = evaluate(
            &p,
            &ov(&[("Km", "3"), ("Km", "2*Ks + Td")]),
            &Scope::default(),
        )
        .unwrap();
        assert_eq!(s.get("Km"), Some(2.4));
        let e = evaluate(&p, &ov(&[("Kn", "1")]), &Scope::default()).unwrap_err();
        assert_eq!(e.param, "Kn");
        assert!(
            e.message
                .ends_with("cannot be overridden (did you mean 'Ks' or 'Km'?)"),
            "{e}"
        );
        let e = evaluate(&p, &ov(&[("Km", "2*")]), &Scope::default()).unwrap_err();
        assert!(e.message.starts_with("in the override 'Km=2*'"), "{e}");
        assert_eq!(e.column, Some(3));
    }

    #[test]
    fn unknown_names_with_near_matches_and_column() {
        let p = params(&[("To", n(0.8)), ("Td", n(0.4)), ("b1", t("4*Tx + Td"))]);
        let e = evaluate(&p, &[], &Scope::default()).unwrap_err();
        assert_eq!(e.param, "b1");
        assert_eq!(e.message, "unknown name 'Tx' (did you mean 'To' or 'Td'?)");
        assert_eq!(e.column, Some(3));
        assert_eq!(
            e.to_string(),
            "parameter 'b1': unknown name 'Tx' (did you mean 'To' or 'Td'?) (at column 3 of its expression)"
        );
    }

    #[test]
    fn cycles_are_listed_in_order() {
        let p = params(&[("Km", t("Ks")), ("Ks", t("2*Km")), ("Td", n(1.0))]);
        let e = evaluate(&p, &[], &Scope::default()).unwrap_err();
        assert_eq!(e.message, "cycle in parameter definitions: Km -> Ks -> Km");
        assert_eq!(e.param, "Km");
        let p = params(&[
            ("a", n(1.0)),
            ("b", t("c")),
            ("c", t("d + a")),
            ("d", t("b")),
        ]);
        let e = evaluate(&p, &[], &Scope::default()).unwrap_err();
        assert_eq!(
            e.message,
            "cycle in parameter definitions: b -> c -> d -> b"
        );
        let p = params(&[("x", t("x + 1"))]);
        let e = evaluate(&p, &[], &Scope::default()).unwrap_err();
        assert_eq!(e.message, "cycle in parameter definitions: x -> x");
    }

    #[test]
    fn long_chains_do_not_overflow() {
        let mut p = IndexMap::new();
        for i in 0..20_000 {
            p.insert(format!("p{i}"), t(&format!("p{} + 1", i + 1)));
        }
        p.insert("p20000".to_string(), n(0.0));
        let s = evaluate(&p, &[], &Scope::default()).unwrap();
        assert_eq!(s.get("p0"), Some(20_000.0));
    }

    /// A scope whose expressions may call a polynomial-valued `quad(a, b, c)` = a + b s + c s^2.
    fn with_quad() -> Scope {
        let mut functions = Functions::default();
        functions.register_polynomial(expr::PolynomialFunction {
            name: "quad",
            arity: expr::Arity::Exactly(3),
            args: "a, b, c",
            doc: "a + b s + c s^2",
            f: |a| Ok(a.to_vec()),
        });
        Scope::with_functions(functions)
    }

    #[test]
    fn wrong_kinds_and_reserved_names() {
        let e = evaluate(
            &params(&[("K", Value::List(vec![]))]),
            &[],
            &Scope::default(),
        )
        .unwrap_err();
        assert_eq!(e.param, "K");
        assert!(e.message.contains("found a list"), "{e}");
        let e = evaluate(&params(&[("K", Value::Bool(true))]), &[], &Scope::default()).unwrap_err();
        assert!(e.message.contains("found a boolean"), "{e}");
        for bad in ["e", "pi", "s", "exp", "K m", "1K", ""] {
            let e = evaluate(&params(&[(bad, n(1.0))]), &[], &Scope::default()).unwrap_err();
            assert_eq!(e.param, bad);
        }
        // A registered polynomial-valued function's name is taken too.
        let e = evaluate(&params(&[("quad", n(1.0))]), &[], &with_quad()).unwrap_err();
        assert_eq!(
            (e.param.as_str(), e.message.as_str()),
            (
                "quad",
                "'quad' is the name of a function: rename the parameter"
            )
        );
        // An overridden default must still be valid.
        let e = evaluate(
            &params(&[("K", t("2*"))]),
            &ov(&[("K", "1")]),
            &Scope::default(),
        )
        .unwrap_err();
        assert!(e.message.contains("ends after '*'"), "{e}");
    }

    #[test]
    fn non_finite_values_are_errors() {
        let e = evaluate(&params(&[("K", t("1/0"))]), &[], &Scope::default()).unwrap_err();
        assert!(e.message.contains("evaluates to inf ('1/0')"), "{e}");
        let e = evaluate(&params(&[("K", n(f64::NAN))]), &[], &Scope::default()).unwrap_err();
        assert!(e.message.contains("evaluates to NaN"), "{e}");
        let e = evaluate(&params(&[("K", t("quad(2, 1, 1)"))]), &[], &with_quad()).unwrap_err();
        assert!(
            e.message.contains("only allowed in a transfer function"),
            "{e}"
        );
    }

    #[test]
    fn outer_scope_is_a_fallback() {
        let mut outer = Scope::default();
        outer.values.insert("Td".into(), 0.3);
        outer.values.insert("Ks".into(), 0.01);
        let p = params(&[("Ks", n(1.0)), ("Tm", t("Td")), ("K", t("Ks"))]);
        let s = evaluate(&p, &[], &outer).unwrap();
        // File params first (shadowing Ks), then unshadowed outer names.
        assert_eq!(keys(&s), vec!["Ks", "Tm", "K", "Td"]);
        assert_eq!(s.get("K"), Some(1.0));
        assert_eq!(s.get("Tm"), Some(0.3));
    }

    fn long(value: Value, range: Option<Value>) -> Value {
        let mut fields = IndexMap::new();
        fields.insert("value".to_string(), value);
        if let Some(r) = range {
            fields.insert("range".to_string(), r);
        }
        Value::Map(fields)
    }

    #[test]
    fn long_form_means_its_value_and_carries_a_range() {
        let range = Value::List(vec![Value::Number(0.0), Value::Number(1.0)]);
        let kp = long(t("0.0791/(Km*Tm^2)"), Some(range));
        let p = params(&[
            ("Km", Value::Number(1.0)),
            ("Tm", Value::Number(0.4)),
            ("Kp", kp.clone()),
        ]);
        let s = evaluate(&p, &[], &Scope::default()).unwrap();
        // The same number the short form `Kp: 0.0791/(Km*Tm^2)` gives, bit for bit.
        assert_eq!(s.get("Kp"), Some(0.0791 / (1.0 * 0.4f64.powf(2.0))));
        assert_eq!(declared_range("Kp", &kp).unwrap(), Some([0.0, 1.0]));
        // An override replaces the value; the range stays a slider's business.
        let s = evaluate(&p, &[("Kp".into(), "0.3".into())], &Scope::default()).unwrap();
        assert_eq!(s.get("Kp"), Some(0.3));
        assert_eq!(declared_range("Km", &Value::Number(1.0)).unwrap(), None);
    }

    #[test]
    fn malformed_long_forms_say_what_is_valid() {
        let e = evaluate(
            &params(&[(
                "K",
                long(
                    Value::Number(1.0),
                    Some(Value::List(vec![Value::Number(2.0), Value::Number(1.0)])),
                ),
            )]),
            &[],
            &Scope::default(),
        )
        .unwrap_err();
        assert_eq!(e.param, "K");
        assert!(
            e.message
                .contains("two finite numbers [lo, hi] with lo < hi"),
            "{}",
            e.message
        );
        let e = evaluate(
            &params(&[("K", long(Value::Number(1.0), Some(t("wide"))))]),
            &[],
            &Scope::default(),
        )
        .unwrap_err();
        assert!(
            e.message
                .contains("must be a list [lo, hi] of two numbers, found a string"),
            "{}",
            e.message
        );
        let mut fields = IndexMap::new();
        fields.insert(
            "range".to_string(),
            Value::List(vec![Value::Number(0.0), Value::Number(1.0)]),
        );
        let e = evaluate(
            &params(&[("K", Value::Map(fields.clone()))]),
            &[],
            &Scope::default(),
        )
        .unwrap_err();
        assert!(e.message.contains("needs a `value:`"), "{}", e.message);
        fields.insert("step".to_string(), Value::Number(0.1));
        fields.insert("value".to_string(), Value::Number(0.5));
        let e = evaluate(
            &params(&[("K", Value::Map(fields))]),
            &[],
            &Scope::default(),
        )
        .unwrap_err();
        assert!(e.message.contains("unknown field `step`"), "{}", e.message);
    }
}
