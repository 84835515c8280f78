//! Reading and writing the reference map text format, with every bad cell reported at once.

use std::fmt;

use crate::error::{MapError, MapErrorKind};

use super::{
    Cell, FIRST_AGENT, FIRST_TARGET, FLOOR, FLOOR_READ, LAST_AGENT, MAX_AGENTS, MAX_SIDE, MAX_TARGETS, Map, Pos, WALL,
    agent_char, bfs, target_char,
};

/// The problem in plain words, with its row and column when it has them (here, beside the limits
/// it names).
impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let (Some(r), Some(c)) = (self.row, self.col) {
            write!(f, "row {r}, column {c}: ")?;
        } else if let Some(r) = self.row {
            write!(f, "row {r}: ")?;
        }
        match &self.kind {
            MapErrorKind::Empty => write!(f, "the map is empty"),
            MapErrorKind::TooLarge { rows, cols } => {
                write!(f, "the map is {rows}x{cols}; at most {MAX_SIDE}x{MAX_SIDE} is allowed")
            }
            MapErrorKind::UnknownChar(ch) => {
                write!(f, "unknown character {ch:?} (use '#' wall, ' ' floor, '1'-'9' agents, 'A'-'H' targets)")
            }
            MapErrorKind::Ragged { len, expected } => {
                write!(f, "ragged row: {len} cells, the first row has {expected}")
            }
            MapErrorKind::MissingBorder => write!(f, "the outer ring must be walls ('#')"),
            MapErrorKind::DuplicateAgent(d) => write!(f, "agent {d} appears twice"),
            MapErrorKind::AgentGap(d) => write!(f, "agent {d} is missing but a higher digit is present"),
            MapErrorKind::ZeroAgent => write!(f, "agent digits start at 1"),
            MapErrorKind::NoAgents => write!(f, "the map has no agent start ('1'-'9')"),
            MapErrorKind::DuplicateTarget(c) => write!(f, "target {c} appears twice"),
            MapErrorKind::TargetGap(c) => write!(f, "target {c} is missing but a later letter is present"),
            MapErrorKind::TooManyTargets(c) => {
                write!(f, "{c:?} is not a target letter: targets are 'A' to 'H' (at most {MAX_TARGETS})")
            }
            MapErrorKind::NotText => {
                write!(
                    f,
                    "this is not a map text file: it holds binary data (a map is rows of '#', ' ', '1'-'9', 'A'-'H')"
                )
            }
            MapErrorKind::TargetBlocked => write!(f, "target on a wall or outside the grid"),
            MapErrorKind::StartBlocked => write!(f, "agent start on a wall or outside the grid"),
            MapErrorKind::Overlap => write!(f, "two agents or targets on one cell"),
            MapErrorKind::Unreachable => write!(f, "no agent can reach this target"),
        }
    }
}

impl Map {
    /// Parses the reference text format; on failure returns every problem found.
    pub fn parse(text: &str) -> Result<Map, Vec<MapError>> {
        // A binary file (an image, a safetensors file) is one problem, not one per byte.
        if text.chars().any(|ch| ch == '\0' || ch == char::REPLACEMENT_CHARACTER) {
            return Err(vec![MapError::whole(MapErrorKind::NotText)]);
        }
        // SPEC 1.1: rows are read with `rstrip()`, so CRLF and trailing blanks vanish.
        let mut lines: Vec<&str> = text.lines().map(str::trim_end).collect();
        while lines.last().is_some_and(|l| l.is_empty()) {
            lines.pop();
        }
        if lines.is_empty() {
            return Err(vec![MapError::whole(MapErrorKind::Empty)]);
        }
        let rows = lines.len();
        let cols = lines[0].chars().count();
        if cols == 0 {
            return Err(vec![MapError::at(0, 0, MapErrorKind::Empty)]);
        }
        if rows > MAX_SIDE || cols > MAX_SIDE || lines.iter().any(|l| l.chars().count() > MAX_SIDE) {
            let widest = lines.iter().map(|l| l.chars().count()).max().unwrap_or(cols);
            return Err(vec![MapError::whole(MapErrorKind::TooLarge { rows, cols: widest })]);
        }

        let mut errors = Vec::new();
        let mut cells = vec![Cell::Wall; rows * cols];
        let mut starts: [Option<Pos>; MAX_AGENTS] = [None; MAX_AGENTS];
        let mut targets: [Option<Pos>; 26] = [None; 26];
        for (r, line) in lines.iter().enumerate() {
            let len = line.chars().count();
            if len != cols {
                errors.push(MapError::at(r, len.min(cols), MapErrorKind::Ragged { len, expected: cols }));
            }
            for (c, ch) in line.chars().enumerate().take(cols) {
                let pos = Pos::new(r, c);
                let cell = &mut cells[r * cols + c];
                match ch {
                    WALL => *cell = Cell::Wall,
                    FLOOR | FLOOR_READ => *cell = Cell::Floor,
                    '0' => errors.push(MapError::at(r, c, MapErrorKind::ZeroAgent)),
                    FIRST_AGENT..=LAST_AGENT => {
                        *cell = Cell::Floor;
                        let d = ch as u8 - FIRST_AGENT as u8 + 1;
                        let slot = &mut starts[usize::from(d - 1)];
                        if slot.is_some() {
                            errors.push(MapError::at(r, c, MapErrorKind::DuplicateAgent(d)));
                        } else {
                            *slot = Some(pos);
                        }
                    }
                    // Letters past the last target are read as targets, to say there are too many.
                    FIRST_TARGET..='Z' => {
                        *cell = Cell::Floor;
                        let m = usize::from(ch as u8 - FIRST_TARGET as u8);
                        if m >= MAX_TARGETS {
                            errors.push(MapError::at(r, c, MapErrorKind::TooManyTargets(ch)));
                        } else if targets[m].is_some() {
                            errors.push(MapError::at(r, c, MapErrorKind::DuplicateTarget(ch)));
                        } else {
                            targets[m] = Some(pos);
                        }
                    }
                    other => errors.push(MapError::at(r, c, MapErrorKind::UnknownChar(other))),
                }
            }
        }
        let starts = contiguous(&starts, &mut errors, |i| MapErrorKind::AgentGap(i as u8 + 1));
        let targets = contiguous(&targets[..MAX_TARGETS], &mut errors, |i| MapErrorKind::TargetGap(target_char(i)));
        if starts.is_empty() && !errors.iter().any(|e| matches!(e.kind, MapErrorKind::ZeroAgent)) {
            errors.push(MapError::whole(MapErrorKind::NoAgents));
        }
        if !errors.is_empty() {
            // Structural errors first; placement checks need a well-formed grid.
            errors.extend(border_errors(rows, cols, &cells));
            return Err(errors);
        }
        Map::new(rows, cols, cells, starts, targets)
    }

    /// Writes the map in the reference text format, LF line endings, one row per line.
    pub fn to_text(&self) -> String {
        let mut out = String::with_capacity((self.cols + 1) * self.rows);
        for r in 0..self.rows {
            for c in 0..self.cols {
                out.push(self.char_at(Pos::new(r, c)));
            }
            out.push('\n');
        }
        out
    }

    /// The character the text format uses for `p`.
    pub fn char_at(&self, p: Pos) -> char {
        if let Some(i) = self.starts.iter().position(|&s| s == p) {
            return agent_char(i);
        }
        if let Some(m) = self.targets.iter().position(|&t| t == p) {
            return target_char(m);
        }
        match self.cell(p) {
            Cell::Wall => WALL,
            Cell::Floor => FLOOR,
        }
    }

    /// Every rule a map must satisfy; empty when valid.
    pub(super) fn validate(&self) -> Vec<MapError> {
        let (rows, cols) = (self.rows, self.cols);
        if rows == 0 || cols == 0 || self.cells.len() != rows * cols {
            return vec![MapError::whole(MapErrorKind::Empty)];
        }
        if rows > MAX_SIDE || cols > MAX_SIDE {
            return vec![MapError::whole(MapErrorKind::TooLarge { rows, cols })];
        }
        let mut errors = border_errors(rows, cols, &self.cells);
        if self.starts.is_empty() {
            errors.push(MapError::whole(MapErrorKind::NoAgents));
        }
        if self.starts.len() > MAX_AGENTS {
            errors.push(MapError::whole(MapErrorKind::AgentGap(MAX_AGENTS as u8 + 1)));
        }
        if self.targets.len() > MAX_TARGETS {
            errors.push(MapError::whole(MapErrorKind::TooManyTargets(target_char(MAX_TARGETS))));
        }
        let mut seen = std::collections::HashSet::new();
        for (i, &p) in self.starts.iter().chain(&self.targets).enumerate() {
            let (r, c) = (p.row as usize, p.col as usize);
            if !self.is_free(p) {
                let kind = if i < self.starts.len() { MapErrorKind::StartBlocked } else { MapErrorKind::TargetBlocked };
                errors.push(MapError::at(r, c, kind));
            } else if !seen.insert(p) {
                errors.push(MapError::at(r, c, MapErrorKind::Overlap));
            }
        }
        if errors.is_empty() {
            let reach = bfs(self, self.starts.iter().copied());
            for &t in &self.targets {
                if reach.get(self, t).is_none() {
                    errors.push(MapError::at(t.row as usize, t.col as usize, MapErrorKind::Unreachable));
                }
            }
        }
        errors
    }
}

/// Keeps the leading run of filled slots and reports every later filled slot after a gap.
fn contiguous(slots: &[Option<Pos>], errors: &mut Vec<MapError>, gap: impl Fn(usize) -> MapErrorKind) -> Vec<Pos> {
    let n = slots.iter().take_while(|s| s.is_some()).count();
    for (i, slot) in slots.iter().enumerate().skip(n) {
        if let Some(p) = slot {
            errors.push(MapError::at(p.row as usize, p.col as usize, gap(n)));
            let _ = i;
        }
    }
    slots[..n].iter().flatten().copied().collect()
}

fn border_errors(rows: usize, cols: usize, cells: &[Cell]) -> Vec<MapError> {
    let mut errors = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let on_ring = r == 0 || c == 0 || r + 1 == rows || c + 1 == cols;
            if on_ring && cells[r * cols + c] != Cell::Wall {
                errors.push(MapError::at(r, c, MapErrorKind::MissingBorder));
            }
        }
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<(Option<usize>, Option<usize>, MapErrorKind)> {
        Map::parse(text).unwrap_err().into_iter().map(|e| (e.row, e.col, e.kind)).collect()
    }

    #[test]
    fn parses_a_small_map() {
        let map = Map::parse("#####\r\n#1 A#\n# 2B#\n#####\n").unwrap();
        assert_eq!((map.rows(), map.cols()), (4, 5));
        assert_eq!(map.starts(), &[Pos::new(1, 1), Pos::new(2, 2)]);
        assert_eq!(map.targets(), &[Pos::new(1, 3), Pos::new(2, 3)]);
        assert_eq!(Map::parse(&map.to_text()).unwrap(), map);
    }

    #[test]
    fn reports_every_bad_cell() {
        let errs = kinds("#####\n#1x1#\n#  #\n#####\n");
        assert!(errs.contains(&(Some(1), Some(2), MapErrorKind::UnknownChar('x'))));
        assert!(errs.contains(&(Some(1), Some(3), MapErrorKind::DuplicateAgent(1))));
        assert!(errs.contains(&(Some(2), Some(4), MapErrorKind::Ragged { len: 4, expected: 5 })));
    }

    #[test]
    fn gaps_and_limits() {
        assert!(kinds("#####\n#1 3#\n#####\n").contains(&(Some(1), Some(3), MapErrorKind::AgentGap(2))));
        assert!(kinds("#####\n#1 B#\n#####\n").contains(&(Some(1), Some(3), MapErrorKind::TargetGap('A'))));
        assert!(kinds("#####\n#1 I#\n#####\n").contains(&(Some(1), Some(3), MapErrorKind::TooManyTargets('I'))));
        assert_eq!(kinds("#####\n#   #\n#####\n"), vec![(None, None, MapErrorKind::NoAgents)]);
        assert_eq!(kinds(""), vec![(None, None, MapErrorKind::Empty)]);
        assert!(matches!(kinds(&"#".repeat(65))[0].2, MapErrorKind::TooLarge { .. }));
    }

    #[test]
    fn unreachable_target_and_border() {
        assert_eq!(kinds("######\n#1#A #\n######\n"), vec![(Some(1), Some(3), MapErrorKind::Unreachable)]);
        assert_eq!(kinds("#####\n#1 A#\n# ###\n"), vec![(Some(2), Some(1), MapErrorKind::MissingBorder)]);
    }

    #[test]
    fn doors_are_rejected() {
        assert!(kinds("#####\n#1$A#\n#####\n").contains(&(Some(1), Some(2), MapErrorKind::UnknownChar('$'))));
        assert_eq!(kinds("#####\n#1\0A#\n#####\n"), vec![(None, None, MapErrorKind::NotText)]);
        assert_eq!(
            kinds(&String::from_utf8_lossy(&[0x89, b'P', b'N', b'G', 0xff])),
            vec![(None, None, MapErrorKind::NotText)]
        );
    }
}
