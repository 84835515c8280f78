//! A matrix seen inside a slice: its first element, its shape and its row and column steps, so
//! that a product reads transposes and blocks without copying them.

/// A row-major-or-strided view of an `rows x cols` matrix inside a slice: element `(i, j)` is at
/// `offset + i * rs + j * cs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct View {
    /// First element.
    pub offset: usize,
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Step between rows.
    pub rs: usize,
    /// Step between columns.
    pub cs: usize,
}

impl View {
    /// A dense row-major `rows x cols` matrix at `offset`.
    pub fn dense(offset: usize, rows: usize, cols: usize) -> Self {
        Self { offset, rows, cols, rs: cols, cs: 1 }
    }

    /// The same elements read as the transpose (`cols x rows`).
    pub fn t(self) -> Self {
        Self { rows: self.cols, cols: self.rows, rs: self.cs, cs: self.rs, ..self }
    }

    /// Whether every element lies inside a slice of `len` elements.
    pub(super) fn fits(&self, len: usize) -> bool {
        self.rows == 0 || self.cols == 0 || self.offset + (self.rows - 1) * self.rs + (self.cols - 1) * self.cs < len
    }

    /// Whether distinct `(i, j)` are distinct elements (so a write never lands twice).
    pub(super) fn injective(&self) -> bool {
        (self.cs >= 1 && self.rs >= self.cols * self.cs) || (self.rs >= 1 && self.cs >= self.rows * self.rs)
    }
}
