//! Text to syntax tree: the pest parser, then one `lower_*` function per grammar rule.

use std::ops::ControlFlow;

use pest::iterators::{Pair, Pairs};
use pest::Parser as _;

use super::ast::*;
use crate::diag::{shorten, Diagnostic, FileId, Span};
use crate::units::Ratio;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/rdaa.pest"]
struct RdaaParser;

/// Deepest bracket nesting accepted. Real models need a handful; the limit keeps pest's
/// recursive descent far from the end of the stack.
pub const MAX_NESTING: usize = 64;
/// Deepest expression tree accepted after lowering (operators chain without brackets).
pub const MAX_EXPR_DEPTH: usize = 200;
/// Largest source accepted, in bytes.
pub const MAX_SOURCE_BYTES: usize = 8 << 20;

/// pest's effort limit (E0005) grows with the input: a fixed budget rejected valid files
/// for their size alone (a 5 MB comment, a mission of 29,000 legs). What stays bounded is
/// the effort per token and per byte, which only backtracking can exceed. A file of 8 MiB
/// of one-byte tokens gets about 1.8e9 calls.
const BASE_CALLS: usize = 20_000_000;
/// Calls allowed per token; a leg with a label and three expressions costs about 50.
const CALLS_PER_TOKEN: usize = 200;
/// Calls allowed per byte, for whitespace and comments (a comment costs about 3 per byte).
const CALLS_PER_BYTE: usize = 8;

fn call_budget(bytes: usize, tokens: usize) -> usize {
    BASE_CALLS + CALLS_PER_TOKEN * tokens + CALLS_PER_BYTE * bytes
}

/// pest's call limit and error detail are process-wide settings read when a parse starts:
/// parses on other threads (tests, tools) must not see each other's settings.
static PEST_SETTINGS: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs pest with the budget for `tokens`; a failure becomes one diagnostic.
fn run_pest<'t>(file: FileId, rule: Rule, text: &'t str, tokens: usize) -> Result<Pairs<'t, Rule>, Vec<Diagnostic>> {
    let _settings = PEST_SETTINGS.lock().unwrap_or_else(|e| e.into_inner());
    pest::set_call_limit(std::num::NonZeroUsize::new(call_budget(text.len(), tokens)));
    let e = match RdaaParser::parse(rule, text) {
        Ok(pairs) => return Ok(pairs),
        Err(e) => e,
    };
    if let pest::error::ErrorVariant::CustomError { message } = &e.variant {
        if message.contains("limit reached") {
            let at = match e.location {
                pest::error::InputLocation::Pos(p) => p,
                pest::error::InputLocation::Span((s, _)) => s,
            };
            let hint = format!(
                "the parser's effort is bounded by the size of the file ({} calls for this one), \
                 which only deeply backtracking input exceeds; simplify the nesting around here",
                call_budget(text.len(), tokens)
            );
            return Err(vec![Diagnostic::error("E0005", "the parser gave up on this input (too complex)")
                .at(Span::new(file, at, at))
                .label("gave up here")
                .hint(hint)]);
        }
    }
    // pest's error detail costs time on every parse, so it is collected only to explain a
    // failure: it knows the furthest position reached and the literal tokens expected there.
    pest::set_error_detail(true);
    let detail = RdaaParser::parse(rule, text).err().and_then(|e| e.parse_attempts()).map(|a| Furthest {
        pos: a.max_position,
        rules: a.call_stacks().iter().filter_map(|c| c.deepest.get_rule().copied()).collect(),
        tokens: a.expected_tokens().iter().map(|t| t.to_string()).collect(),
    });
    pest::set_error_detail(false);
    Err(vec![pest_error(file, text, e, detail.as_ref())])
}

/// What pest's error detail says about the furthest position it reached.
struct Furthest {
    pos: usize,
    /// The rules that failed there.
    rules: Vec<Rule>,
    /// The literal tokens expected there (and `BUILTIN_RULE` for classes such as `LETTER`).
    tokens: Vec<String>,
}

/// Parses one source text. Runs on a thread with a large stack so that pathological input
/// (100,000 nested brackets or chained `^`) is rejected with a diagnostic, never a crash.
pub fn parse_file(file: FileId, text: &str) -> Result<File, Vec<Diagnostic>> {
    let tokens = prescan(file, text)?;
    let owned = text.to_string();
    let handle =
        std::thread::Builder::new().name("rdaa-parse".into()).stack_size(256 << 20).spawn(move || parse_inner(file, &owned, tokens));
    match handle {
        Ok(h) => h.join().unwrap_or_else(|_| Err(vec![Diagnostic::error("E0001", "internal error: the parser stopped unexpectedly")])),
        Err(_) => parse_inner(file, text, tokens),
    }
}

/// Cheap checks before pest runs: size, NUL bytes (binary files), bracket depth. Returns
/// the number of tokens outside comments (roughly: words, numbers, strings, punctuation),
/// which sets pest's effort budget.
fn prescan(file: FileId, text: &str) -> Result<usize, Vec<Diagnostic>> {
    match first_problem(file, text) {
        ControlFlow::Continue(tokens) => Ok(tokens),
        ControlFlow::Break(d) => Err(vec![d]),
    }
}

/// The scan itself: it breaks off at the first problem, or goes on to count the tokens.
fn first_problem(file: FileId, text: &str) -> ControlFlow<Diagnostic, usize> {
    if text.len() > MAX_SOURCE_BYTES {
        return ControlFlow::Break(
            Diagnostic::error("E0002", format!("file is too large ({} bytes; the limit is {} bytes)", text.len(), MAX_SOURCE_BYTES))
                .hint("rdaa files are small text files; is this the right file?"),
        );
    }
    if let Some(pos) = text.find('\0') {
        return ControlFlow::Break(
            Diagnostic::error("E0003", "this looks like a binary file, not rdaa source")
                .at(Span::new(file, pos, pos + 1))
                .label("NUL byte")
                .hint("pass a .rdaa text file"),
        );
    }
    let mut depth = 0usize;
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut tokens = 0usize;
    let mut in_word = false;
    while i < bytes.len() {
        let b = bytes[i];
        let word_byte = b.is_ascii_alphanumeric() || b == b'_' || b == b'.' || b >= 0x80;
        if !word_byte || b == b'"' {
            in_word = false;
        }
        match b {
            b'"' => {
                tokens += 1;
                // Strings end on the same line; an open one is the user's real problem, and
                // naming it beats pest's "expected a string".
                let close = bytes[i + 1..].iter().position(|&c| c == b'"' || c == b'\n');
                match close {
                    Some(k) if bytes[i + 1 + k] == b'"' => i += k + 1,
                    _ => {
                        return ControlFlow::Break(
                            Diagnostic::error("E0103", "unterminated string")
                                .at(Span::new(file, i, i + 1))
                                .label("this string is not closed on its line")
                                .hint("add the closing `\"`; strings cannot span lines"),
                        )
                    }
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => match text[i + 2..].find("*/") {
                Some(k) => i += k + 3,
                None => {
                    return ControlFlow::Break(
                        Diagnostic::error("E0104", "unterminated block comment")
                            .at(Span::new(file, i, i + 2))
                            .label("this comment is never closed")
                            .hint("close it with `*/`"),
                    )
                }
            },
            b'(' | b'[' | b'{' => {
                tokens += 1;
                depth += 1;
                if depth > MAX_NESTING {
                    return ControlFlow::Break(
                        Diagnostic::error("E0004", format!("brackets nested more than {MAX_NESTING} deep"))
                            .at(Span::new(file, i, i + 1))
                            .label("too deep here")
                            .hint("split the expression with `let` definitions"),
                    );
                }
            }
            b')' | b']' | b'}' => {
                tokens += 1;
                depth = depth.saturating_sub(1);
            }
            _ if b.is_ascii_whitespace() => {}
            _ if word_byte => {
                if !in_word {
                    tokens += 1;
                    in_word = true;
                }
            }
            _ => tokens += 1,
        }
        i += 1;
    }
    ControlFlow::Continue(tokens)
}

fn parse_inner(file: FileId, text: &str, tokens: usize) -> Result<File, Vec<Diagnostic>> {
    let mut pairs = run_pest(file, Rule::file, text, tokens)?;
    let mut lw = Lower { file, errors: Vec::new(), depth: 0 };
    let top = pairs.next().expect("the file rule always yields one pair");
    let mut items = Vec::new();
    for p in top.into_inner() {
        if p.as_rule() == Rule::EOI {
            break;
        }
        if let Some(item) = lw.item(p) {
            items.push(item);
        }
    }
    if lw.errors.is_empty() {
        Ok(File { items })
    } else {
        Err(lw.errors)
    }
}

/// Parses a single expression (tests, and `rdaa eval`-style tools).
pub fn parse_expr(file: FileId, text: &str) -> Result<Expr, Vec<Diagnostic>> {
    let tokens = prescan(file, text)?;
    let mut pairs = run_pest(file, Rule::expr_only, text, tokens)?;
    let mut lw = Lower { file, errors: Vec::new(), depth: 0 };
    let p = pairs.next().unwrap().into_inner().next().unwrap();
    let e = lw.expr(p);
    if lw.errors.is_empty() {
        Ok(e)
    } else {
        Err(lw.errors)
    }
}

/// Parses a unit expression alone (CSV headers).
pub fn parse_unit(file: FileId, text: &str) -> Result<UnitExpr, Vec<Diagnostic>> {
    let mut pairs = run_pest(file, Rule::unit_only, text, text.len())?;
    let mut lw = Lower { file, errors: Vec::new(), depth: 0 };
    let p = pairs.next().unwrap().into_inner().next().unwrap();
    let u = lw.unit_expr(p);
    if lw.errors.is_empty() {
        Ok(u)
    } else {
        Err(lw.errors)
    }
}

/// What a rule is called in messages ("expected a unit", not "expected unit_power").
fn rule_name(r: &Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match r {
        EOI => "end of file",
        item | use_item | import_item | model_item | geometry_item | mission_item | atmosphere_item | pipeline_item | study_item => {
            "an item (`use`, `import`, `model`, `geometry`, `mission`, `atmosphere`, `pipeline` or `study`)"
        }
        use_kw => "`use`",
        import_kw => "`import`",
        model_kw => "`model`",
        geometry_kw => "`geometry`",
        mission_kw => "`mission`",
        atmosphere_kw => "`atmosphere`",
        pipeline_kw => "`pipeline`",
        study_kw => "`study`",
        input_decl | in_kw => "`in`",
        output_decl | out_kw => "`out`",
        let_decl | let_kw => "`let`",
        output_assign => "an assignment `name = expression`",
        param_def => "a parameter `name = expression`",
        extends_clause | extends_kw => "`extends`",
        start_point | start_kw => "`start (x, y, z)`",
        leg | move_leg | hover_leg | leg_kind | climb_kw | descend_kw | cruise_kw | hover_kw => {
            "a leg (`climb`, `cruise`, `descend` or `hover`)"
        }
        to_kw => "`to`",
        for_kw => "`for`",
        length_clause | length_kw => "`length`",
        point => "a point `(x, y, z)`",
        table_source | table_kw => "`table \"file.csv\"`",
        isa_source | isa1976_kw => "`isa1976`",
        state_decl | state_kw => "`state`",
        stage_decl | stage_kw => "`stage`",
        binding => "an input binding `name = expression`",
        rate_decl | rate_kw => "`rate`",
        output_def | output_kw => "`output`",
        reduction | last_kw | first_kw | sum_kw | mean_kw | integral_kw | min_kw | max_kw | end_kw => {
            "a reduction (`last`, `first`, `sum`, `mean`, `integral`, `min`, `max`, `end`)"
        }
        integrator_def | integrator_kw => "`integrator euler step <time>`",
        euler_kw => "`euler`",
        step_kw => "`step`",
        run_def | run_kw => "`run <pipeline> on <geometries> over <missions>`",
        on_kw => "`on`",
        over_kw => "`over`",
        with_kw => "`with`",
        geometry_ref => "a geometry name",
        expr | if_expr | binary | unary | power | postfix | call | callee | path | bool_lit | quantity | number => "an expression",
        departure | as_kw => "`as <unit> because \"reason\"`",
        because_kw => "`because \"reason\"`",
        if_kw => "`if`",
        then_kw => "`then`",
        else_kw => "`else`",
        or_op | and_op | le_op | ge_op | eq_op | ne_op | lt_op | gt_op | add_op | sub_op | mul_op | div_op => "an operator",
        neg_op | not_op => "an expression",
        literal_unit | simple_unit_chain | bracket_unit | unit_expr | unit_div | unit_product | unit_power | unit_atom | unit_expr_ws
        | unit_one | unit_symbol => "a unit",
        exponent => "an integer or fraction exponent",
        string | string_body => "a string in double quotes",
        dotted_id => "a dotted module id (`hover.momentum`)",
        ident | ident_raw => "a name",
        keyword => return None,
        _ => return None,
    })
}

/// A character that may continue a name (the grammar's `ident_raw`).
fn is_name_char(c: char) -> bool {
    c.is_alphabetic() || c.is_ascii_digit() || c == '_' || unicode_normalization::char::is_combining_mark(c)
}

/// The word at `pos` as the grammar reads words, or its first character.
fn word_at(text: &str, pos: usize) -> &str {
    let rest = &text[pos..];
    let len: usize = rest.chars().take_while(|&c| is_name_char(c)).map(char::len_utf8).sum();
    match (len, rest.chars().next()) {
        (0, Some(c)) => &rest[..c.len_utf8()],
        _ => &rest[..len],
    }
}

fn describe_found(text: &str, pos: usize) -> String {
    match text[pos..].chars().next() {
        None => "end of file".to_string(),
        Some(c) if c.is_whitespace() => "whitespace".to_string(),
        Some(_) => format!("`{}`", shorten(word_at(text, pos))),
    }
}

/// Whether pest's message would name what it found among what it expected ("expected
/// `state`, found `state`"): a construct that starts here failed further on, and pest
/// reports the start because no rule, only a literal such as `:`, failed there.
fn contradicts(positives: &[Rule], word: &str) -> bool {
    if word.is_empty() || !word.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_') {
        return false;
    }
    let quoted = format!("`{word}`");
    if positives.iter().any(|r| rule_name(r) == Some(quoted.as_str())) {
        return true;
    }
    let takes_name = [Rule::ident, Rule::output_assign, Rule::param_def, Rule::binding, Rule::geometry_ref];
    !is_keyword(word) && positives.iter().any(|r| takes_name.contains(r))
}

/// The syntax error at the furthest position pest reached, from its error detail.
fn furthest_error(file: FileId, text: &str, at: &Furthest, start: usize, keywords: &[&str]) -> Option<Diagnostic> {
    let pos = at.pos;
    if pos <= start || pos > text.len() || !text.is_char_boundary(pos) {
        return None;
    }
    // Layout, and what would continue the name before: a name could always be longer.
    let not_syntax = ["//", "#", "/*", " ", "\t", "\r", "\n", "\u{FEFF}", "BUILTIN_RULE", "_"];
    // A literal that failed is named by itself; pest names the rule around it as the
    // failed rule too (`let` for the `=` of a `let`), so rules count only without literals.
    let mut names: Vec<String> =
        at.tokens.iter().filter(|t| !not_syntax.contains(&t.as_str()) && !t.contains("..")).map(|t| format!("`{t}`")).collect();
    if names.is_empty() {
        names = at.rules.iter().filter_map(|r| rule_name(r).map(str::to_string)).collect();
    }
    names.sort();
    names.dedup();
    if names.len() > 1 {
        names.retain(|n| n != "a name");
    }
    if names.is_empty() {
        return None;
    }
    let found = describe_found(text, pos);
    let end = text[pos..].chars().next().map(|c| pos + c.len_utf8()).unwrap_or(pos);
    let mut d = Diagnostic::error("E0100", format!("syntax error: expected {}, found {found}", one_of(&names)))
        .at(Span::new(file, pos, end))
        .label(format!("unexpected {found}"));
    if let Some(c) = text[pos..].chars().next().filter(|&c| c.is_alphanumeric() && !is_name_char(c)) {
        d = d.hint(format!("`{c}` cannot be part of a name: names are letters, the digits 0-9 and `_`"));
    } else if let Some(h) = keyword_run_on(text, start, keywords) {
        d = d.hint(h);
    }
    Some(d)
}

/// `inx: m` for `in x: m`: the word at `start` begins with a keyword expected there.
fn keyword_run_on(text: &str, start: usize, keywords: &[&str]) -> Option<String> {
    let word = word_at(text, start);
    let kw = keywords.iter().find(|k| word.len() > k.len() && word.starts_with(*k))?;
    Some(format!(
        "`{}` is read as one name; a keyword needs a space after it: did you mean `{kw} {}`?",
        shorten(word),
        shorten(&word[kw.len()..])
    ))
}

/// `a`, `a or b`, `a, b or c`.
fn one_of<S: AsRef<str>>(names: &[S]) -> String {
    match names {
        [] => "valid rdaa syntax".to_string(),
        [one] => one.as_ref().to_string(),
        [rest @ .., last] => format!("{} or {}", rest.iter().map(|s| s.as_ref()).collect::<Vec<_>>().join(", "), last.as_ref()),
    }
}

fn pest_error(file: FileId, text: &str, e: pest::error::Error<Rule>, detail: Option<&Furthest>) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let (start, end) = match e.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((s, e)) => (s, e),
    };
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        if contradicts(positives, word_at(text, start)) {
            let keywords: Vec<&str> = positives
                .iter()
                .filter_map(rule_name)
                .filter_map(|n| n.strip_prefix('`')?.strip_suffix('`'))
                .filter(|k| is_keyword(k))
                .collect();
            if let Some(d) = detail.and_then(|a| furthest_error(file, text, a, start, &keywords)) {
                return d;
            }
        }
    }
    // Point at the offending character (or the end of input).
    let end = if end > start { end } else { text[start..].chars().next().map(|c| start + c.len_utf8()).unwrap_or(start) };
    let found = describe_found(text, start);
    let (message, hint) = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            let mut names: Vec<&str> = positives.iter().filter_map(rule_name).collect();
            names.sort();
            names.dedup();
            let expected = one_of(&names);
            let word = word_at(text, start);
            let item_kw = ["model", "geometry", "mission", "atmosphere", "pipeline", "study", "sweep", "use", "import"];
            let hint = if item_kw.contains(&word) && e.line_col != pest::error::LineColLocation::Pos((1, 1)) {
                Some(format!("a new `{word}` starts here: is a closing `}}` or `)` missing before it?"))
            } else if positives.contains(&Rule::ident) && found.starts_with('`') && is_keyword(word) {
                Some(format!("{found} is a keyword and cannot be used as a name"))
            } else if found == "end of file" {
                Some("the file ends too early: is a closing `}` or `)` missing?".to_string())
            } else {
                text[start..]
                    .chars()
                    .next()
                    .filter(|&c| c.is_alphanumeric() && !is_name_char(c))
                    .map(|c| format!("`{c}` cannot be part of a name: names are letters, the digits 0-9 and `_`"))
            };
            (format!("syntax error: expected {expected}, found {found}"), hint)
        }
        ErrorVariant::CustomError { message } => (message.clone(), None),
    };
    let mut d = Diagnostic::error("E0100", message).at(Span::new(file, start, end)).label(format!("unexpected {found}"));
    if let Some(h) = hint {
        d = d.hint(h);
    }
    d
}

fn is_keyword(w: &str) -> bool {
    RdaaParser::parse(Rule::keyword, w).map(|p| p.as_str() == w).unwrap_or(false)
}

struct Lower {
    file: FileId,
    errors: Vec<Diagnostic>,
    /// Current recursion depth of `expr_d`; past the limit lowering stops descending.
    depth: usize,
}

type P<'a> = Pair<'a, Rule>;

impl Lower {
    fn span(&self, p: &P) -> Span {
        let s = p.as_span();
        Span::new(self.file, s.start(), s.end())
    }
    /// Names are kept in NFC; the span still points at the text as written.
    fn ident(&self, p: P) -> Ident {
        Ident { name: super::nfc(p.as_str()).into_owned(), span: self.span(&p) }
    }
    fn string(&self, p: P) -> Str {
        let span = self.span(&p);
        let body = p.into_inner().next().map(|b| b.as_str().to_string()).unwrap_or_default();
        Str { value: body, span }
    }

    fn item(&mut self, p: P) -> Option<Item> {
        let span = self.span(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        Some(match rule {
            Rule::use_item => Item::Use(self.ident(it.next()?)),
            Rule::import_item => Item::Import(self.string(it.next()?)),
            Rule::model_item => {
                let id = self.ident(it.next()?);
                let mut title = None;
                let mut members = Vec::new();
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        _ => members.push(self.model_member(m)),
                    }
                }
                Item::Model(Model { id, title, members, span })
            }
            Rule::geometry_item => {
                let name = self.ident(it.next()?);
                let (mut title, mut extends, mut params) = (None, None, Vec::new());
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        Rule::extends_clause => extends = m.into_inner().find(|x| x.as_rule() == Rule::ident).map(|x| self.ident(x)),
                        _ => params.push(self.param(m)),
                    }
                }
                Item::Geometry(Geometry { name, title, extends, params, span })
            }
            Rule::mission_item => {
                let name = self.ident(it.next()?);
                let mut title = None;
                let mut start = None;
                let mut legs = Vec::new();
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        Rule::start_point => {
                            let pt = m.into_inner().find(|x| x.as_rule() == Rule::point)?;
                            start = Some(self.point(pt));
                        }
                        _ => legs.push(self.leg(m)),
                    }
                }
                Item::Mission(Mission { name, title, start: start?, legs, span })
            }
            Rule::atmosphere_item => {
                let name = self.ident(it.next()?);
                let src = it.next()?;
                let source = match src.as_rule() {
                    Rule::table_source => AtmosphereSource::Table(self.string(src.into_inner().find(|x| x.as_rule() == Rule::string)?)),
                    _ => AtmosphereSource::Isa1976,
                };
                Item::Atmosphere(Atmosphere { name, source, span })
            }
            Rule::pipeline_item => {
                let name = self.ident(it.next()?);
                let mut title = None;
                let mut members = Vec::new();
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        _ => members.push(self.pipeline_member(m)),
                    }
                }
                Item::Pipeline(Pipeline { name, title, members, span })
            }
            Rule::study_item => {
                let name = self.ident(it.next()?);
                let (mut title, mut step, mut runs) = (None, None, Vec::new());
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        Rule::integrator_def => {
                            let e = m.into_inner().find(|x| x.as_rule() == Rule::expr)?;
                            step = Some(self.expr(e));
                        }
                        _ => runs.push(self.run(m)),
                    }
                }
                Item::Study(Study { name, title, step, runs, span })
            }
            Rule::sweep_item => Item::Sweep(Box::new(self.sweep(it, span)?)),
            _ => return None,
        })
    }

    fn sweep<'a>(&mut self, mut it: impl Iterator<Item = P<'a>>, span: Span) -> Option<Sweep> {
        let name = self.ident(it.next()?);
        let mut sw = Sweep {
            name,
            title: None,
            step: None,
            pipeline: None,
            geometry: None,
            missions: Vec::new(),
            vary: Vec::new(),
            sample: Sample::Grid,
            records: Vec::new(),
            cost: None,
            constraints: Vec::new(),
            rank: None,
            span,
        };
        for m in it {
            let mspan = self.span(&m);
            match m.as_rule() {
                Rule::string => sw.title = Some(self.string(m)),
                Rule::integrator_def => sw.step = m.into_inner().find(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e)),
                Rule::sweep_run => {
                    let mut ids = m.into_inner().filter(|x| x.as_rule() == Rule::ident).map(|x| self.ident(x));
                    sw.pipeline = ids.next();
                    sw.geometry = ids.next();
                    sw.missions = ids.collect();
                }
                Rule::vary_def => {
                    let mut vi = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let name = self.ident(vi.next()?);
                    let lv = vi.next()?.into_inner().next()?;
                    let levels = if lv.as_rule() == Rule::list_levels {
                        Levels::List(lv.into_inner().map(|e| self.expr(e)).collect())
                    } else {
                        Levels::Call(self.expr(lv))
                    };
                    let unit = vi.next().map(|u| self.unit_expr(u));
                    sw.vary.push(Vary { name, levels, unit, span: mspan });
                }
                Rule::sample_def => {
                    let inner = m.into_inner().find(|x| !is_kw(x.as_rule()));
                    sw.sample = match inner {
                        Some(r) if r.as_rule() == Rule::sample_random => {
                            let mut ri = r.into_inner();
                            let latin = ri.next().map(|k| k.as_rule() == Rule::latin_kw).unwrap_or(false);
                            let mut exprs = ri.filter(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e));
                            let (n, seed) = (exprs.next()?, exprs.next()?);
                            if latin {
                                Sample::Latin { n, seed }
                            } else {
                                Sample::Random { n, seed }
                            }
                        }
                        _ => Sample::Grid,
                    };
                }
                Rule::record_def => {
                    let mut ri = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let name = self.ident(ri.next()?);
                    let value = self.expr(ri.next()?);
                    let unit = ri.next().map(|u| self.unit_expr(u));
                    sw.records.push(Record { name, value, unit });
                }
                Rule::cost_def => {
                    let mut ci = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let e = self.expr(ci.next()?);
                    let unit = ci.next().map(|u| self.unit_expr(u));
                    sw.cost = Some((e, unit));
                }
                Rule::constraint_def => {
                    let mut ci = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let n = self.ident(ci.next()?);
                    sw.constraints.push((n, self.expr(ci.next()?)));
                }
                Rule::rank_def => sw.rank = m.into_inner().find(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e)),
                _ => {}
            }
        }
        Some(sw)
    }

    fn model_member(&mut self, p: P) -> ModelMember {
        let rule = p.as_rule();
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let name = self.ident(it.next().unwrap());
        match rule {
            Rule::input_decl => {
                let unit = self.unit_expr(it.next().unwrap());
                let default = it.next().map(|e| self.expr(e));
                ModelMember::Input { name, unit, default }
            }
            Rule::output_decl => ModelMember::Output { name, unit: self.unit_expr(it.next().unwrap()) },
            Rule::let_decl => {
                let (unit, value) = self.opt_unit_then_expr(it);
                ModelMember::Let { name, unit, value }
            }
            _ => ModelMember::Assign { name, value: self.expr(it.next().unwrap()) },
        }
    }

    fn opt_unit_then_expr<'a>(&mut self, mut it: impl Iterator<Item = P<'a>>) -> (Option<UnitExpr>, Expr) {
        let a = it.next().unwrap();
        if a.as_rule() == Rule::unit_expr {
            let u = self.unit_expr(a);
            (Some(u), self.expr(it.next().unwrap()))
        } else {
            (None, self.expr(a))
        }
    }

    fn param(&mut self, p: P) -> Param {
        let mut it = p.into_inner();
        let name = self.ident(it.next().unwrap());
        let (unit, value) = self.opt_unit_then_expr(it);
        Param { name, unit, value }
    }

    fn point(&mut self, p: P) -> Point {
        let span = self.span(&p);
        Point { coords: p.into_inner().map(|e| self.expr(e)).collect(), span }
    }

    fn leg(&mut self, p: P) -> Leg {
        let span = self.span(&p);
        let inner = p.into_inner().next().unwrap();
        let hover = inner.as_rule() == Rule::hover_leg;
        let mut kind = LegKind::Hover;
        let (mut label, mut to, mut duration, mut length) = (None, None, None, None);
        for m in inner.into_inner() {
            match m.as_rule() {
                Rule::leg_kind => {
                    kind = match m.into_inner().next().unwrap().as_rule() {
                        Rule::climb_kw => LegKind::Climb,
                        Rule::descend_kw => LegKind::Descend,
                        _ => LegKind::Cruise,
                    }
                }
                Rule::string => label = Some(self.string(m)),
                Rule::point => to = Some(self.point(m)),
                Rule::expr => duration = Some(self.expr(m)),
                Rule::length_clause => {
                    length = m.into_inner().find(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e));
                }
                _ => {}
            }
        }
        if hover {
            kind = LegKind::Hover;
        }
        Leg { kind, label, to, duration: duration.unwrap(), length, span }
    }

    fn pipeline_member(&mut self, p: P) -> PipelineMember {
        let span = self.span(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let name = self.ident(it.next().unwrap());
        match rule {
            Rule::state_decl => {
                let unit = self.unit_expr(it.next().unwrap());
                PipelineMember::State { name, unit, init: self.expr(it.next().unwrap()) }
            }
            Rule::stage_decl => {
                let module = self.ident(it.next().unwrap());
                let bindings = it
                    .map(|b| {
                        let mut bi = b.into_inner();
                        let n = self.ident(bi.next().unwrap());
                        (n, self.expr(bi.next().unwrap()))
                    })
                    .collect();
                PipelineMember::Stage { name, module, bindings, span }
            }
            Rule::let_decl => {
                let (unit, value) = self.opt_unit_then_expr(it);
                PipelineMember::Let { name, unit, value }
            }
            Rule::rate_decl => PipelineMember::Rate { name, value: self.expr(it.next().unwrap()) },
            _ => {
                let red = it.next().unwrap();
                let reduction_span = self.span(&red);
                let reduction = match red.into_inner().next().unwrap().as_rule() {
                    Rule::last_kw => Reduction::Last,
                    Rule::first_kw => Reduction::First,
                    Rule::sum_kw => Reduction::Sum,
                    Rule::mean_kw => Reduction::Mean,
                    Rule::integral_kw => Reduction::Integral,
                    Rule::min_kw => Reduction::Min,
                    Rule::max_kw => Reduction::Max,
                    _ => Reduction::End,
                };
                let value = self.expr(it.next().unwrap());
                let unit = it.next().map(|u| self.unit_expr(u));
                PipelineMember::Output { name, reduction, reduction_span, value, unit }
            }
        }
    }

    fn run(&mut self, p: P) -> Run {
        let span = self.span(&p);
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let pipeline = self.ident(it.next().unwrap());
        let mut geometries = Vec::new();
        let mut missions = Vec::new();
        for m in it {
            match m.as_rule() {
                Rule::geometry_ref => {
                    let mut gi = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let name = self.ident(gi.next().unwrap());
                    let overrides = gi.map(|pd| self.param(pd)).collect();
                    geometries.push(GeometryRef { name, overrides });
                }
                _ => missions.push(self.ident(m)),
            }
        }
        Run { pipeline, geometries, missions, span }
    }

    // ------------------------------------------------------------ units

    fn unit_expr(&mut self, p: P) -> UnitExpr {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::unit_expr => {
                let mut it = p.into_inner();
                let mut acc = self.unit_expr(it.next().unwrap());
                // unit_product (unit_div unit_product)*
                while it.next().is_some() {
                    let rhs = self.unit_expr(it.next().unwrap());
                    let s = acc.span.to(rhs.span);
                    acc = UnitExpr { kind: UnitKind::Div(Box::new(acc), Box::new(rhs)), span: s };
                }
                acc
            }
            Rule::unit_product => {
                let mut it = p.into_inner();
                let mut acc = self.unit_expr(it.next().unwrap());
                for rhs in it {
                    let rhs = self.unit_expr(rhs);
                    let s = acc.span.to(rhs.span);
                    acc = UnitExpr { kind: UnitKind::Mul(Box::new(acc), Box::new(rhs)), span: s };
                }
                acc
            }
            Rule::simple_unit_chain => {
                let mut it = p.into_inner();
                let mut acc = self.unit_expr(it.next().unwrap());
                for rhs in it {
                    let rhs = self.unit_expr(rhs);
                    let s = acc.span.to(rhs.span);
                    acc = UnitExpr { kind: UnitKind::Div(Box::new(acc), Box::new(rhs)), span: s };
                }
                acc
            }
            Rule::literal_unit | Rule::bracket_unit | Rule::unit_expr_ws => self.unit_expr(p.into_inner().next().unwrap()),
            Rule::unit_power => {
                let mut it = p.into_inner();
                let base = self.unit_expr(it.next().unwrap());
                match it.next() {
                    None => base,
                    Some(e) => {
                        let txt: String = e.as_str().chars().filter(|c| *c != '(' && *c != ')').collect();
                        let ratio = parse_ratio(&txt);
                        match ratio {
                            Some(r) => UnitExpr { kind: UnitKind::Pow(Box::new(base), r), span },
                            None => {
                                self.errors.push(
                                    Diagnostic::error("E0101", format!("unit exponent `{}` is out of range", e.as_str())).at(self.span(&e)),
                                );
                                base
                            }
                        }
                    }
                }
            }
            Rule::unit_atom => {
                let inner = p.into_inner().next().unwrap();
                match inner.as_rule() {
                    Rule::unit_one => UnitExpr { kind: UnitKind::One, span },
                    Rule::unit_symbol => UnitExpr { kind: UnitKind::Symbol(inner.as_str().to_string()), span },
                    _ => self.unit_expr(inner),
                }
            }
            _ => UnitExpr { kind: UnitKind::One, span },
        }
    }

    // ------------------------------------------------------------ expressions

    fn depth_check(&mut self, e: &Expr, depth: usize) {
        if depth == MAX_EXPR_DEPTH + 1 {
            self.errors.push(
                Diagnostic::error("E0006", format!("expression nested more than {MAX_EXPR_DEPTH} levels deep"))
                    .at(e.span)
                    .hint("each operator of a chain like `a + b + c` counts as a level; split it with `let` definitions"),
            );
        }
    }

    fn expr(&mut self, p: P) -> Expr {
        self.expr_d(p).0
    }

    /// Lowers an expression and returns its tree depth, so over-deep trees are rejected here
    /// and later phases may recurse freely.
    fn expr_d(&mut self, p: P) -> (Expr, usize) {
        let span = self.span(&p);
        // Chained `^` and nested `if` nest in the parse tree itself; stop before the stack
        // does, with one diagnostic for the whole expression.
        if self.depth > 4 * MAX_EXPR_DEPTH {
            if !self.errors.iter().any(|d| d.code == "E0006") {
                self.errors.push(
                    Diagnostic::error("E0006", format!("expression nested more than {MAX_EXPR_DEPTH} levels deep"))
                        .at(Span::new(self.file, span.start as usize, span.start as usize + 1))
                        .label("too deep from here on")
                        .hint("split it with `let` definitions"),
                );
            }
            return (Expr { kind: ExprKind::Bool(false), span }, MAX_EXPR_DEPTH + 1);
        }
        self.depth += 1;
        let out = self.expr_inner(p, span);
        self.depth -= 1;
        out
    }

    fn expr_inner(&mut self, p: P, span: Span) -> (Expr, usize) {
        match p.as_rule() {
            Rule::expr => {
                let mut it = p.into_inner();
                let (e, d) = self.expr_d(it.next().unwrap());
                match it.next() {
                    None => (e, d),
                    Some(dep) => {
                        let mut di = dep.into_inner().filter(|x| !is_kw(x.as_rule()));
                        let unit = self.unit_expr(di.next().unwrap());
                        let reason = self.string(di.next().unwrap());
                        let out = Expr { kind: ExprKind::Departure { expr: Box::new(e), unit, reason }, span };
                        self.depth_check(&out, d + 1);
                        (out, d + 1)
                    }
                }
            }
            Rule::if_expr => {
                let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
                let first = it.next().unwrap();
                if first.as_rule() == Rule::binary {
                    return self.expr_d(first);
                }
                let (c, d1) = self.expr_d(first);
                let (a, d2) = self.expr_d(it.next().unwrap());
                let (b, d3) = self.expr_d(it.next().unwrap());
                let d = 1 + d1.max(d2).max(d3);
                let out = Expr { kind: ExprKind::If(Box::new(c), Box::new(a), Box::new(b)), span };
                self.depth_check(&out, d);
                (out, d)
            }
            Rule::binary => self.binary(p),
            Rule::unary => {
                let mut ops = Vec::new();
                let mut operand = None;
                for x in p.into_inner() {
                    match x.as_rule() {
                        Rule::neg_op => ops.push((UnOp::Neg, self.span(&x))),
                        Rule::not_op => ops.push((UnOp::Not, self.span(&x))),
                        _ => operand = Some(self.expr_d(x)),
                    }
                }
                let (mut e, mut d) = operand.unwrap();
                for (op, s) in ops.into_iter().rev() {
                    let sp = s.to(e.span);
                    e = Expr { kind: ExprKind::Unary(op, Box::new(e)), span: sp };
                    d += 1;
                    self.depth_check(&e, d);
                }
                (e, d)
            }
            Rule::power => {
                let mut it = p.into_inner();
                let (base, d1) = self.expr_d(it.next().unwrap());
                match it.next() {
                    None => (base, d1),
                    Some(ex) => {
                        let (ex, d2) = self.expr_d(ex);
                        let d = 1 + d1.max(d2);
                        let out = Expr { kind: ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(ex)), span };
                        self.depth_check(&out, d);
                        (out, d)
                    }
                }
            }
            Rule::postfix => self.expr_d(p.into_inner().next().unwrap()),
            Rule::quantity => {
                let mut it = p.into_inner();
                let num = it.next().unwrap();
                let text_span = self.span(&num);
                // A literal whose digits are not all zero but which reads as 0 (`1e-400`) has
                // underflowed: it would silently become zero.
                let underflows = |t: &str| t.split(['e', 'E']).next().is_some_and(|m| m.bytes().any(|b| (b'1'..=b'9').contains(&b)));
                let value = match num.as_str().parse::<f64>() {
                    Ok(v) if v == 0.0 && underflows(num.as_str()) => {
                        self.errors.push(
                            Diagnostic::error("E0102", format!("number `{}` is out of range", shorten(num.as_str())))
                                .at(text_span)
                                .label("too small for a 64-bit float: it would be read as 0")
                                .hint("numbers other than 0 must be at least about 4.9e-324 in size; write 0 if zero is meant"),
                        );
                        0.0
                    }
                    Ok(v) if v.is_finite() => v,
                    _ => {
                        self.errors.push(
                            Diagnostic::error("E0102", format!("number `{}` is out of range", shorten(num.as_str())))
                                .at(text_span)
                                .label("not representable as a finite 64-bit float")
                                .hint("numbers must lie within about ±1.8e308"),
                        );
                        0.0
                    }
                };
                let unit = it.next().map(|u| self.unit_expr(u));
                (Expr { kind: ExprKind::Number { value, text_span, unit }, span }, 1)
            }
            Rule::bool_lit => {
                let v = p.into_inner().next().unwrap().as_rule() == Rule::true_kw;
                (Expr { kind: ExprKind::Bool(v), span }, 1)
            }
            Rule::path => {
                let parts: Vec<Ident> = p.into_inner().map(|x| self.ident(x)).collect();
                (Expr { kind: ExprKind::Path(parts), span }, 1)
            }
            Rule::call => {
                let mut it = p.into_inner();
                let callee: Vec<Ident> = it.next().unwrap().into_inner().map(|x| self.ident(x)).collect();
                let mut d = 1;
                let args = it
                    .map(|a| {
                        let (e, da) = self.expr_d(a);
                        d = d.max(da + 1);
                        e
                    })
                    .collect();
                let out = Expr { kind: ExprKind::Call { callee, args }, span };
                self.depth_check(&out, d);
                (out, d)
            }
            _ => self.expr_d(p.into_inner().next().unwrap()),
        }
    }

    /// Precedence climbing over the flat `unary (op unary)*` list, with explicit stacks.
    fn binary(&mut self, p: P) -> (Expr, usize) {
        let mut operands: Vec<(Expr, usize)> = Vec::new();
        let mut ops: Vec<BinOp> = Vec::new();
        for x in p.into_inner() {
            let op = match x.as_rule() {
                Rule::or_op => Some(BinOp::Or),
                Rule::and_op => Some(BinOp::And),
                Rule::le_op => Some(BinOp::Le),
                Rule::ge_op => Some(BinOp::Ge),
                Rule::eq_op => Some(BinOp::Eq),
                Rule::ne_op => Some(BinOp::Ne),
                Rule::lt_op => Some(BinOp::Lt),
                Rule::gt_op => Some(BinOp::Gt),
                Rule::add_op => Some(BinOp::Add),
                Rule::sub_op => Some(BinOp::Sub),
                Rule::mul_op => Some(BinOp::Mul),
                Rule::div_op => Some(BinOp::Div),
                _ => None,
            };
            match op {
                Some(op) => {
                    while let Some(&top) = ops.last() {
                        if top.precedence() >= op.precedence() {
                            ops.pop();
                            self.reduce(&mut operands, top);
                        } else {
                            break;
                        }
                    }
                    ops.push(op);
                }
                None => {
                    let e = self.expr_d(x);
                    operands.push(e);
                }
            }
        }
        while let Some(top) = ops.pop() {
            self.reduce(&mut operands, top);
        }
        operands.pop().unwrap()
    }

    fn reduce(&mut self, operands: &mut Vec<(Expr, usize)>, op: BinOp) {
        let (b, db) = operands.pop().unwrap();
        let (a, da) = operands.pop().unwrap();
        let span = a.span.to(b.span);
        let d = 1 + da.max(db);
        let e = Expr { kind: ExprKind::Binary(op, Box::new(a), Box::new(b)), span };
        self.depth_check(&e, d);
        operands.push((e, d));
    }
}

fn parse_ratio(s: &str) -> Option<Ratio> {
    let (n, d) = match s.split_once('/') {
        Some((n, d)) => (n.parse::<i64>().ok()?, d.parse::<i64>().ok()?),
        None => (s.parse::<i64>().ok()?, 1),
    };
    if n.abs() > 1000 || d == 0 || d > 1000 {
        return None;
    }
    Ratio::new(n, d)
}

fn is_kw(r: Rule) -> bool {
    use Rule::*;
    matches!(
        r,
        use_kw
            | import_kw
            | model_kw
            | in_kw
            | out_kw
            | let_kw
            | geometry_kw
            | extends_kw
            | mission_kw
            | start_kw
            | to_kw
            | for_kw
            | length_kw
            | atmosphere_kw
            | table_kw
            | pipeline_kw
            | state_kw
            | stage_kw
            | rate_kw
            | output_kw
            | study_kw
            | integrator_kw
            | euler_kw
            | step_kw
            | run_kw
            | on_kw
            | over_kw
            | with_kw
            | as_kw
            | because_kw
            | if_kw
            | then_kw
            | else_kw
            | hover_kw
            | sweep_kw
            | vary_kw
            | sample_kw
            | grid_kw
            | seed_kw
            | record_kw
            | cost_kw
            | constraint_kw
            | rank_kw
    )
}
