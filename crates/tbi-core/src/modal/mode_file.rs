//! Reader of the native tbi mode file (format version 1, documented in docs/formats.md).
//!
//! The file is plain text, one record a line, `#` starts a comment:
//!
//! ```text
//! tbi-modes 1
//! units SI
//! nodes 2
//! 1 0.0 0.0 0.0          # id x y z [m]
//! 2 25.0 0.0 0.0
//! modes 1 components uz ry
//! 1 5.0 0.01             # index frequency [Hz] damping ratio ('-' = not given)
//! shape 1
//! 1 0.0 -0.0015          # node id, then one value per component
//! 2 0.0 0.0015
//! set rail_left rail 2   # name kind count, then the node ids
//! 1 2
//! end
//! ```
//!
//! Every error names the file, the line and the field.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::component::Component;
use super::node_set::{NodeSet, SetKind};
use crate::error::{Error, Result};

/// Current (and only) version of the native mode format.
pub const FORMAT_VERSION: u32 = 1;

/// Largest number of shape values (modes × nodes × components) a mode file may hold: 2³⁰
/// values are 8 GiB, far beyond any bridge model a passage needs.
pub const MAX_SHAPE_VALUES: usize = 1 << 30;

/// One node of the mode file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    pub id: i64,
    /// Coordinates \[m\].
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// The content of a mode file, validated: mass-normalised modes at nodes, and named node sets.
#[derive(Debug, Clone)]
pub struct ModeFile {
    pub nodes: Vec<Node>,
    /// Natural frequencies \[Hz\], positive, in file order.
    pub frequencies_hz: Vec<f64>,
    /// Modal damping ratio per mode, where the file gives one.
    pub damping: Vec<Option<f64>>,
    /// Components present in every shape, in column order.
    pub components: Vec<Component>,
    /// Shape values, `[mode][node][component]` row-major (SI, mass-normalised).
    pub shapes: Vec<f64>,
    pub sets: Vec<NodeSet>,
    /// Where the modes came from (the path, for messages).
    pub source: PathBuf,
    index_of_id: HashMap<i64, usize>,
}

impl ModeFile {
    /// Reads and validates a native mode file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let raw = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8(raw).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
            Error::Parse {
                file: path.to_path_buf(),
                line,
                field: "text".into(),
                reason: format!("not UTF-8 text (byte {at})"),
            }
        })?;
        Self::parse(&text, path)
    }

    /// Parses mode-file text; `path` is used in error messages only.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        Parser::new(text, path).parse()
    }

    /// Mode data built in memory (e.g. by an importer of another solver's files): `shapes` is
    /// `[mode][node][component]` row-major, `source` names the data in messages. Checked as a
    /// file is: unique node ids, one value per mode, node and component, a `uz` component, and
    /// sets whose nodes exist. The order of the rail nodes is checked when a
    /// [`RailLine`](super::RailLine) is built from a set.
    ///
    /// # Errors
    /// `Parse` (line 0, naming the field) for data that fails a check.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        source: impl Into<PathBuf>,
        nodes: Vec<Node>,
        frequencies_hz: Vec<f64>,
        damping: Vec<Option<f64>>,
        components: Vec<Component>,
        shapes: Vec<f64>,
        sets: Vec<NodeSet>,
    ) -> Result<Self> {
        let source = source.into();
        let err = |field: &str, reason: String| Error::Parse {
            file: source.clone(),
            line: 0,
            field: field.to_string(),
            reason,
        };
        let mut index_of_id = HashMap::with_capacity(nodes.len());
        for (i, n) in nodes.iter().enumerate() {
            if index_of_id.insert(n.id, i).is_some() {
                return Err(err("nodes", format!("node {} is defined twice", n.id)));
            }
        }
        let expected = frequencies_hz.len() * nodes.len() * components.len();
        if shapes.len() != expected {
            return Err(err(
                "shapes",
                format!(
                    "{} values for {} modes x {} nodes x {} components",
                    shapes.len(),
                    frequencies_hz.len(),
                    nodes.len(),
                    components.len()
                ),
            ));
        }
        if damping.len() != frequencies_hz.len() {
            return Err(err(
                "damping",
                format!(
                    "{} values for {} modes",
                    damping.len(),
                    frequencies_hz.len()
                ),
            ));
        }
        if !components.contains(&Component::Uz) {
            return Err(err("components", "no 'uz' component".to_string()));
        }
        for set in &sets {
            if let Some(id) = set.node_ids.iter().find(|id| !index_of_id.contains_key(id)) {
                return Err(err(
                    &format!("set {}", set.name),
                    format!("node {id} is not among the nodes"),
                ));
            }
        }
        Ok(ModeFile {
            nodes,
            frequencies_hz,
            damping,
            components,
            shapes,
            sets,
            source,
            index_of_id,
        })
    }

    pub fn n_modes(&self) -> usize {
        self.frequencies_hz.len()
    }

    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Position of a node id in [`ModeFile::nodes`].
    pub fn node_index(&self, id: i64) -> Option<usize> {
        self.index_of_id.get(&id).copied()
    }

    /// Position of the node `id` of the set `set_name`, or an error naming both (the reader checks
    /// every set's nodes, but the fields are public: a changed file gets an error, not a panic).
    pub fn set_node_index(&self, set_name: &str, id: i64) -> Result<usize> {
        self.node_index(id).ok_or_else(|| {
            Error::invalid(
                format!("set {set_name}"),
                id,
                "node id is not in the mode file",
            )
        })
    }

    /// Column of the vertical displacement uz, or an error (the reader requires it; see
    /// [`ModeFile::set_node_index`] on changed files).
    pub fn uz_index(&self) -> Result<usize> {
        self.component_index(Component::Uz)
            .ok_or_else(|| Error::invalid("components", "no uz", "the mode file has no uz"))
    }

    /// Column of a component, if the file carries it.
    pub fn component_index(&self, component: Component) -> Option<usize> {
        self.components.iter().position(|&c| c == component)
    }

    /// Shape value of `mode` at node position `node` for component column `comp`.
    pub fn value(&self, mode: usize, node: usize, comp: usize) -> f64 {
        let nc = self.components.len();
        self.shapes[(mode * self.nodes.len() + node) * nc + comp]
    }

    /// The node set called `name`.
    pub fn set(&self, name: &str) -> Result<&NodeSet> {
        self.sets.iter().find(|s| s.name == name).ok_or_else(|| {
            let known: Vec<&str> = self.sets.iter().map(|s| s.name.as_str()).collect();
            Error::Parse {
                file: self.source.clone(),
                line: 0,
                field: format!("set {name}"),
                reason: format!("no such node set (the file has: {})", known.join(", ")),
            }
        })
    }

    /// Names of the sets of a kind, in file order.
    pub fn set_names(&self, kind: SetKind) -> Vec<&str> {
        self.sets
            .iter()
            .filter(|s| s.kind == kind)
            .map(|s| s.name.as_str())
            .collect()
    }
}

/// A non-empty, non-comment line with its 1-based number.
struct Line<'a> {
    number: usize,
    tokens: Vec<&'a str>,
}

struct Parser<'a> {
    path: PathBuf,
    lines: Vec<Line<'a>>,
    pos: usize,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, path: &Path) -> Self {
        let lines = text
            .lines()
            .enumerate()
            .filter_map(|(i, raw)| {
                let content = raw.split('#').next().unwrap_or("");
                let tokens: Vec<&str> = content.split_whitespace().collect();
                (!tokens.is_empty()).then_some(Line {
                    number: i + 1,
                    tokens,
                })
            })
            .collect();
        Parser {
            path: path.to_path_buf(),
            lines,
            pos: 0,
        }
    }

    fn err(&self, line: usize, field: impl Into<String>, reason: impl Into<String>) -> Error {
        Error::Parse {
            file: self.path.clone(),
            line,
            field: field.into(),
            reason: reason.into(),
        }
    }

    fn last_line_number(&self) -> usize {
        self.lines.last().map_or(0, |l| l.number)
    }

    /// Lines not read yet.
    fn remaining_lines(&self) -> usize {
        self.lines.len() - self.pos
    }

    /// Tokens not read yet.
    fn remaining_tokens(&self) -> usize {
        self.lines[self.pos..].iter().map(|l| l.tokens.len()).sum()
    }

    /// Refuses a declared count of rows that the rest of the file cannot hold, before anything
    /// is allocated for them (each row takes at least one line, or one token for `per_token`).
    fn check_declared(
        &self,
        line: usize,
        field: &str,
        count: usize,
        per_token: bool,
    ) -> Result<()> {
        let (room, unit) = if per_token {
            (self.remaining_tokens(), "values")
        } else {
            (self.remaining_lines(), "lines")
        };
        if count > room {
            return Err(self.err(
                line,
                field,
                format!("declares {count} entries but only {room} {unit} follow in the file"),
            ));
        }
        Ok(())
    }

    fn next_line(&mut self, expecting: &str) -> Result<&Line<'a>> {
        if self.pos >= self.lines.len() {
            let n = self.last_line_number();
            return Err(self.err(n, expecting, "unexpected end of file"));
        }
        self.pos += 1;
        Ok(&self.lines[self.pos - 1])
    }

    /// Reads a header line `keyword args...` and returns its tokens after the keyword.
    fn header(&mut self, keyword: &str) -> Result<(usize, Vec<&'a str>)> {
        let line = self.next_line(keyword)?;
        let (number, tokens) = (line.number, line.tokens.clone());
        if tokens[0] != keyword {
            return Err(self.err(
                number,
                keyword,
                format!("expected '{keyword}', found '{}'", tokens[0]),
            ));
        }
        Ok((number, tokens[1..].to_vec()))
    }

    fn parse(mut self) -> Result<ModeFile> {
        let (n, args) = self.header("tbi-modes")?;
        let version: u32 = self.parse_count(n, "tbi-modes version", args.first().copied())?;
        if version != FORMAT_VERSION {
            return Err(self.err(
                n,
                "tbi-modes version",
                format!("version {version} is not supported (this reader knows {FORMAT_VERSION})"),
            ));
        }
        let (n, args) = self.header("units")?;
        if args != ["SI"] {
            return Err(self.err(
                n,
                "units",
                format!("only 'SI' is supported, found '{}'", args.join(" ")),
            ));
        }
        let nodes = self.parse_nodes()?;
        let index_of_id: HashMap<i64, usize> =
            nodes.iter().enumerate().map(|(i, n)| (n.id, i)).collect();
        let (components, frequencies_hz, damping) = self.parse_mode_table()?;
        let shapes =
            self.parse_shapes(&nodes, &index_of_id, components.len(), frequencies_hz.len())?;
        let sets = self.parse_sets(&index_of_id, &nodes)?;
        Ok(ModeFile {
            nodes,
            frequencies_hz,
            damping,
            components,
            shapes,
            sets,
            source: self.path,
            index_of_id,
        })
    }

    fn parse_count<T: std::str::FromStr>(
        &self,
        line: usize,
        field: &str,
        token: Option<&str>,
    ) -> Result<T> {
        let token = token.ok_or_else(|| self.err(line, field, "missing value"))?;
        token.parse::<T>().map_err(|_| {
            self.err(
                line,
                field,
                format!("'{token}' is not a non-negative integer"),
            )
        })
    }

    fn parse_real(&self, line: usize, field: &str, token: &str) -> Result<f64> {
        let v: f64 = token
            .parse()
            .map_err(|_| self.err(line, field, format!("'{token}' is not a number")))?;
        if !v.is_finite() {
            return Err(self.err(line, field, format!("non-finite value '{token}'")));
        }
        Ok(v)
    }

    fn expect_columns(&self, line: &Line, n: usize, what: &str) -> Result<()> {
        if line.tokens.len() != n {
            return Err(self.err(
                line.number,
                what,
                format!("expected {n} columns, found {}", line.tokens.len()),
            ));
        }
        Ok(())
    }

    fn parse_nodes(&mut self) -> Result<Vec<Node>> {
        let (n, args) = self.header("nodes")?;
        let count: usize = self.parse_count(n, "nodes count", args.first().copied())?;
        if count == 0 {
            return Err(self.err(n, "nodes count", "a mode file needs at least one node"));
        }
        self.check_declared(n, "nodes count", count, false)?;
        let mut nodes = Vec::with_capacity(count);
        let mut seen: HashMap<i64, usize> = HashMap::with_capacity(count);
        for _ in 0..count {
            let line = self.next_line("node")?;
            let (number, tokens) = (line.number, line.tokens.clone());
            let line = Line { number, tokens };
            self.expect_columns(&line, 4, "node (id x y z)")?;
            let id: i64 = line.tokens[0].parse().map_err(|_| {
                self.err(
                    number,
                    "node id",
                    format!("'{}' is not an integer", line.tokens[0]),
                )
            })?;
            if let Some(first) = seen.insert(id, number) {
                return Err(self.err(
                    number,
                    "node id",
                    format!("duplicate node id {id} (first defined on line {first})"),
                ));
            }
            let x = self.parse_real(number, "node x", line.tokens[1])?;
            let y = self.parse_real(number, "node y", line.tokens[2])?;
            let z = self.parse_real(number, "node z", line.tokens[3])?;
            nodes.push(Node { id, x, y, z });
        }
        Ok(nodes)
    }

    #[allow(clippy::type_complexity)]
    fn parse_mode_table(&mut self) -> Result<(Vec<Component>, Vec<f64>, Vec<Option<f64>>)> {
        let (n, args) = self.header("modes")?;
        let count: usize = self.parse_count(n, "modes count", args.first().copied())?;
        if count == 0 {
            return Err(self.err(n, "modes count", "a mode file needs at least one mode"));
        }
        if args.get(1) != Some(&"components") || args.len() < 3 {
            return Err(self.err(
                n,
                "modes components",
                "expected 'modes COUNT components C1 [C2 ...]'",
            ));
        }
        let mut components = Vec::new();
        for token in &args[2..] {
            let c = Component::from_name(token).ok_or_else(|| {
                self.err(
                    n,
                    "modes components",
                    format!("unknown component '{token}' (known: ux uy uz rx ry rz)"),
                )
            })?;
            if components.contains(&c) {
                return Err(self.err(
                    n,
                    "modes components",
                    format!("component '{token}' listed twice"),
                ));
            }
            components.push(c);
        }
        if !components.contains(&Component::Uz) {
            return Err(self.err(n, "modes components", "component 'uz' is required"));
        }
        self.check_declared(n, "modes count", count, false)?;
        let mut freqs = Vec::with_capacity(count);
        let mut damping = Vec::with_capacity(count);
        for k in 0..count {
            let line = self.next_line("mode")?;
            let line = Line {
                number: line.number,
                tokens: line.tokens.clone(),
            };
            self.expect_columns(&line, 3, "mode (index frequency_hz damping)")?;
            let index: usize = self.parse_count(line.number, "mode index", Some(line.tokens[0]))?;
            if index != k + 1 {
                return Err(self.err(
                    line.number,
                    "mode index",
                    format!("expected mode {}, found {index}", k + 1),
                ));
            }
            let f = self.parse_real(line.number, "frequency_hz", line.tokens[1])?;
            if f <= 0.0 {
                return Err(self.err(
                    line.number,
                    "frequency_hz",
                    format!("frequency must be positive, found {f}"),
                ));
            }
            freqs.push(f);
            let d = match line.tokens[2] {
                "-" => None,
                tok => {
                    let z = self.parse_real(line.number, "damping", tok)?;
                    if !(0.0..1.0).contains(&z) {
                        return Err(self.err(
                            line.number,
                            "damping",
                            format!("damping ratio must be in [0, 1), found {z}"),
                        ));
                    }
                    Some(z)
                }
            };
            damping.push(d);
        }
        Ok((components, freqs, damping))
    }

    fn parse_shapes(
        &mut self,
        nodes: &[Node],
        index_of_id: &HashMap<i64, usize>,
        n_comp: usize,
        n_modes: usize,
    ) -> Result<Vec<f64>> {
        let n_nodes = nodes.len();
        let here = self
            .lines
            .get(self.pos)
            .map_or(self.last_line_number(), |l| l.number);
        // Each shape is a header and one row per node.
        let rows = n_nodes
            .checked_add(1)
            .and_then(|r| r.checked_mul(n_modes))
            .unwrap_or(usize::MAX);
        self.check_declared(here, "shape", rows, false)?;
        let n_values = n_modes
            .checked_mul(n_nodes)
            .and_then(|v| v.checked_mul(n_comp))
            .filter(|&v| v <= MAX_SHAPE_VALUES)
            .ok_or_else(|| {
                self.err(
                    here,
                    "shape",
                    format!(
                        "{n_modes} modes × {n_nodes} nodes × {n_comp} components exceed the \
                         limit of {MAX_SHAPE_VALUES} shape values"
                    ),
                )
            })?;
        let mut shapes = vec![0.0; n_values];
        for mode in 0..n_modes {
            let (n, args) = self.header("shape")?;
            let index: usize = self.parse_count(n, "shape index", args.first().copied())?;
            if index != mode + 1 {
                return Err(self.err(
                    n,
                    "shape index",
                    format!("expected shape {}, found {index}", mode + 1),
                ));
            }
            let mut filled = vec![false; n_nodes];
            for _ in 0..n_nodes {
                let line = self.next_line("shape value")?;
                let line = Line {
                    number: line.number,
                    tokens: line.tokens.clone(),
                };
                if line.tokens[0] == "shape" || line.tokens[0] == "set" || line.tokens[0] == "end" {
                    return Err(self.err(
                        line.number,
                        format!("shape {index}"),
                        format!("expected {n_nodes} node rows, found fewer"),
                    ));
                }
                self.expect_columns(
                    &line,
                    n_comp + 1,
                    &format!("shape {index} row (node id + {n_comp} components)"),
                )?;
                let id: i64 = line.tokens[0].parse().map_err(|_| {
                    self.err(
                        line.number,
                        "shape node id",
                        format!("'{}' is not an integer", line.tokens[0]),
                    )
                })?;
                let node = *index_of_id.get(&id).ok_or_else(|| {
                    self.err(
                        line.number,
                        "shape node id",
                        format!("node {id} is not in the nodes table"),
                    )
                })?;
                if filled[node] {
                    return Err(self.err(
                        line.number,
                        "shape node id",
                        format!("node {id} appears twice in shape {index}"),
                    ));
                }
                filled[node] = true;
                for c in 0..n_comp {
                    let v = self.parse_real(
                        line.number,
                        &format!("shape {index} component {c}"),
                        line.tokens[c + 1],
                    )?;
                    shapes[(mode * n_nodes + node) * n_comp + c] = v;
                }
            }
        }
        Ok(shapes)
    }

    /// Rail nodes carry the wheels in order: x must increase strictly along the set.
    fn check_rail_order(
        &self,
        name: &str,
        ids: &[i64],
        index_of_id: &HashMap<i64, usize>,
        nodes: &[Node],
        line: usize,
    ) -> Result<()> {
        if ids.len() < 2 {
            return Err(self.err(
                line,
                format!("set {name}"),
                "a rail set needs at least two nodes",
            ));
        }
        for w in ids.windows(2) {
            let (a, b) = (nodes[index_of_id[&w[0]]].x, nodes[index_of_id[&w[1]]].x);
            if b <= a {
                return Err(self.err(
                    line,
                    format!("set {name}"),
                    format!("rail nodes must be listed in strictly increasing x: node {} (x = {b}) follows node {} (x = {a})", w[1], w[0]),
                ));
            }
        }
        Ok(())
    }

    fn parse_sets(
        &mut self,
        index_of_id: &HashMap<i64, usize>,
        nodes: &[Node],
    ) -> Result<Vec<NodeSet>> {
        let mut sets: Vec<NodeSet> = Vec::new();
        loop {
            let line = self.next_line("set or end")?;
            let (number, tokens) = (line.number, line.tokens.clone());
            match tokens[0] {
                "end" => break,
                "set" => {}
                other => {
                    return Err(self.err(
                        number,
                        "set",
                        format!("expected 'set' or 'end', found '{other}'"),
                    ));
                }
            }
            if tokens.len() != 4 {
                return Err(self.err(number, "set", "expected 'set NAME KIND COUNT'"));
            }
            let name = tokens[1].to_string();
            if sets.iter().any(|s| s.name == name) {
                return Err(self.err(number, "set name", format!("set '{name}' defined twice")));
            }
            let kind = SetKind::from_name(tokens[2]).ok_or_else(|| {
                self.err(
                    number,
                    "set kind",
                    format!("unknown kind '{}' (known: rail points nodes)", tokens[2]),
                )
            })?;
            let count: usize = self.parse_count(number, "set count", Some(tokens[3]))?;
            self.check_declared(number, "set count", count, true)?;
            let mut ids = Vec::with_capacity(count);
            while ids.len() < count {
                let line = self.next_line(&format!("set {name} ids"))?;
                let (ln, toks) = (line.number, line.tokens.clone());
                for tok in toks {
                    let id: i64 = tok.parse().map_err(|_| {
                        self.err(
                            ln,
                            format!("set {name} id"),
                            format!("'{tok}' is not an integer"),
                        )
                    })?;
                    if !index_of_id.contains_key(&id) {
                        return Err(self.err(
                            ln,
                            format!("set {name} id"),
                            format!("node {id} is not in the nodes table"),
                        ));
                    }
                    ids.push(id);
                }
                if ids.len() > count {
                    return Err(self.err(
                        ln,
                        format!("set {name} count"),
                        format!("set declares {count} ids but lists {}", ids.len()),
                    ));
                }
            }
            if kind == SetKind::Rail {
                self.check_rail_order(&name, &ids, index_of_id, nodes, number)?;
            }
            sets.push(NodeSet {
                name,
                kind,
                node_ids: ids,
                line: number,
            });
        }
        if let Some(extra) = self.lines.get(self.pos) {
            return Err(self.err(extra.number, "end", "content after 'end'"));
        }
        Ok(sets)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "tbi-modes 1\nunits SI\nnodes 3\n1 0 0 0\n2 12.5 0 0\n3 25 0 0\n\
modes 2 components uz ry\n1 5.0 0.01\n2 20.0 -\nshape 1\n1 0 -1\n2 1 0\n3 0 1\n\
shape 2\n1 0 -2\n2 0 2\n3 0 -2\nset rail rail 3\n1 2\n3\nset mid points 1\n2\nend\n";

    fn parse(text: &str) -> Result<ModeFile> {
        ModeFile::parse(text, Path::new("test.modes"))
    }

    #[test]
    fn reads_a_valid_file() {
        let m = parse(GOOD).unwrap();
        assert_eq!(m.n_nodes(), 3);
        assert_eq!(m.n_modes(), 2);
        assert_eq!(m.damping, vec![Some(0.01), None]);
        assert_eq!(m.value(1, 1, 1), 2.0);
        assert_eq!(m.set("rail").unwrap().node_ids, vec![1, 2, 3]);
        assert_eq!(m.set_names(SetKind::Points), vec!["mid"]);
    }

    fn error_of(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = error_of(&GOOD.replace("2 12.5 0 0", "1 12.5 0 0"));
        assert!(
            e.contains("line 5") && e.contains("node id") && e.contains("duplicate"),
            "{e}"
        );
        let e = error_of(&GOOD.replace("2 20.0 -", "2 -20.0 -"));
        assert!(e.contains("line 9") && e.contains("frequency_hz"), "{e}");
        let e = error_of(&GOOD.replace("2 1 0", "2 nan 0"));
        assert!(e.contains("line 12") && e.contains("non-finite"), "{e}");
        let e = error_of(&GOOD.replace("set mid points 1\n2", "set mid points 1\n7"));
        assert!(e.contains("set mid id") && e.contains("node 7"), "{e}");
        let e = error_of(&GOOD.replace("3 0 -2\n", ""));
        assert!(e.contains("shape 2"), "{e}");
        let e = error_of(&GOOD.replace("set rail rail 3\n1 2\n3", "set rail rail 3\n1 3\n2"));
        assert!(
            e.contains("line 18") && e.contains("set rail") && e.contains("increasing x"),
            "{e}"
        );
        let e = error_of(&GOOD.replace("tbi-modes 1", "tbi-modes 2"));
        assert!(e.contains("line 1") && e.contains("version"), "{e}");
    }

    #[test]
    fn a_file_that_is_not_utf8_names_the_line_and_byte() {
        let path = std::env::temp_dir().join(format!("tbi-not-utf8-{}.modes", std::process::id()));
        let mut raw = GOOD.as_bytes().to_vec();
        let at = GOOD.find("nodes").unwrap();
        raw[at] = 0x80;
        std::fs::write(&path, &raw).unwrap();
        let e = ModeFile::read(&path).unwrap_err();
        std::fs::remove_file(&path).unwrap();
        match e {
            Error::Parse { line, reason, .. } => {
                assert_eq!(line, 3);
                assert!(reason.contains(&format!("byte {at}")), "{reason}");
            }
            other => panic!("expected a parse error, got {other}"),
        }
    }

    #[test]
    fn counts_beyond_the_file_are_refused_before_allocating() {
        for (from, to, line, field) in [
            (
                "nodes 3",
                "nodes 18446744073709551615",
                "line 3",
                "nodes count",
            ),
            ("nodes 3", "nodes 4000000000", "line 3", "nodes count"),
            (
                "modes 2 components",
                "modes 4000000000 components",
                "line 7",
                "modes count",
            ),
            (
                "set mid points 1",
                "set mid points 99999999999",
                "line 21",
                "set count",
            ),
            (
                "set rail rail 3",
                "set rail rail 30",
                "line 18",
                "set count",
            ),
        ] {
            let e = error_of(&GOOD.replace(from, to));
            assert!(
                e.contains(line) && e.contains(field) && e.contains("only"),
                "{to}: {e}"
            );
        }
    }

    #[test]
    fn a_count_one_more_than_the_rows_is_still_refused() {
        // Four nodes declared, three given: the fourth row would be the 'modes' header.
        let e = error_of(&GOOD.replace("nodes 3", "nodes 4"));
        assert!(e.contains("line 7") && e.contains("node"), "{e}");
        // Three modes declared, two given.
        let e = error_of(&GOOD.replace("modes 2 components", "modes 3 components"));
        assert!(e.contains("mode"), "{e}");
    }

    #[test]
    fn the_shape_table_is_bounded_by_the_file_and_the_value_limit() {
        let mut p = Parser::new(GOOD, Path::new("t.modes"));
        p.pos = p.lines.len() - 1;
        let node = Node {
            id: 1,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        };
        let e = p
            .parse_shapes(&[node], &HashMap::from([(1, 0)]), 2, usize::MAX)
            .unwrap_err()
            .to_string();
        assert!(e.contains("shape") && e.contains("only"), "{e}");
        assert!(
            parse(GOOD).is_ok(),
            "the limits must not refuse a valid file"
        );
    }
}
