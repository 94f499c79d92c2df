//! Byte offsets and 1-based line and column of the parser's markers.
//!
//! yaml-rust2 marks events by character index; diagnostics need byte offsets, lines and
//! columns. Markers arrive mostly in order but not always (a mapping's end is marked after its
//! last value, a flow mapping's start before its keys), so walking from the start of the text
//! for every marker that goes back made loading quadratic in the file size. A checkpoint every
//! [`STRIDE`] characters bounds each lookup to a short walk: loading stays linear.

/// Characters between checkpoints.
const STRIDE: usize = 64;

/// (char index, byte offset, line, col) of a position in the text.
type Pos = (usize, usize, u32, u32);

/// Position lookups over one text.
pub(super) struct Positions<'s> {
    src: &'s str,
    /// Checkpoint `i` is the position of character `i * STRIDE`.
    checkpoints: Vec<Pos>,
    /// The last position computed (the next marker is usually just after it).
    cursor: Pos,
}

impl<'s> Positions<'s> {
    pub(super) fn new(src: &'s str) -> Self {
        let mut checkpoints = Vec::with_capacity(src.len() / STRIDE + 1);
        let (mut line, mut col) = (1u32, 1u32);
        for (ci, (byte, ch)) in src.char_indices().enumerate() {
            if ci % STRIDE == 0 {
                checkpoints.push((ci, byte, line, col));
            }
            if ch == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        if checkpoints.is_empty() {
            checkpoints.push((0, 0, 1, 1));
        }
        Positions { src, checkpoints, cursor: (0, 0, 1, 1) }
    }

    /// (byte offset, line, col) of a character index (the end of the text past its end).
    pub(super) fn at(&mut self, target: usize) -> (usize, u32, u32) {
        let check = self.checkpoints[(target / STRIDE).min(self.checkpoints.len() - 1)];
        // Walk from the cursor when it is between the checkpoint and the target.
        let from = if self.cursor.0 <= target && self.cursor.0 >= check.0 { self.cursor } else { check };
        let (mut ci, mut byte, mut line, mut col) = from;
        for ch in self.src[byte..].chars() {
            if ci == target {
                break;
            }
            ci += 1;
            byte += ch.len_utf8();
            if ch == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        self.cursor = (ci, byte, line, col);
        (byte, line, col)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slow, obviously right answer: walk from the start.
    fn walk(src: &str, target: usize) -> (usize, u32, u32) {
        let (mut byte, mut line, mut col) = (0, 1, 1);
        for (ci, ch) in src.chars().enumerate() {
            if ci == target {
                break;
            }
            byte += ch.len_utf8();
            if ch == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        (byte, line, col)
    }

    #[test]
    fn lookups_in_any_order_agree_with_a_walk_from_the_start() {
        let line = "ab: \"é€x\"\n    - wait: {name: w, duration: 1ms}\n";
        let src = line.repeat(40);
        let chars = src.chars().count();
        let mut p = Positions::new(&src);
        // Forwards, backwards, jumps, and past the end.
        let order: Vec<usize> = (0..chars).chain((0..chars).rev()).chain((0..chars).map(|i| (i * 7919) % chars)).chain([chars, chars + 5]).collect();
        for t in order {
            assert_eq!(p.at(t), walk(&src, t), "char {t}");
        }
    }

    #[test]
    fn an_empty_text_is_at_line_one() {
        assert_eq!(Positions::new("").at(0), (0, 1, 1));
    }
}
