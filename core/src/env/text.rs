//! The board as text: what `adversar replay` prints each step and Python's `render_mode="ansi"`
//! returns.

use super::Env;

impl Env {
    /// One line per grid row: `#` wall, space floor, the start digit of each agent where it stands,
    /// each target's letter while missing and in lower case once a cooperative agent found it.
    pub fn board_text(&self) -> String {
        let map = self.map();
        let mut grid: Vec<char> = (0..map.len()).map(|i| if map.is_free(map.pos(i)) { ' ' } else { '#' }).collect();
        for (m, (&p, found)) in self.targets().iter().zip(self.found_at()).enumerate() {
            let letter = char::from(b'A' + m as u8);
            grid[map.index(p)] = if found.is_some() { letter.to_ascii_lowercase() } else { letter };
        }
        for (i, &p) in self.positions().iter().enumerate() {
            // Start digits run from 1 to 9 (the map format's limit), so the digit always exists.
            grid[map.index(p)] = char::from_digit(i as u32 + 1, 10).unwrap_or('?');
        }
        let mut out = String::with_capacity(map.len() + map.rows());
        for row in grid.chunks(map.cols()) {
            out.extend(row);
            out.push('\n');
        }
        out
    }
}
