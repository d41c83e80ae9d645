//! The shift registers of the blocks (`Tau` of the differencer, `History` of ORIV): the ST
//! shifts every word down by one per call; here a push is O(1), with the same words in the
//! same order.

use super::real::Real;

/// Pushes between two copies of the window (its words sit at the back of the buffer, and each
/// push writes one word in front of them).
const SLACK: usize = 256;

/// `len` words, newest first.
#[derive(Clone, Debug)]
pub struct ShiftRegister<F: Real> {
    /// The words are `buf[at..at + len]`.
    buf: Vec<F>,
    at: usize,
    len: usize,
}

impl<F: Real> ShiftRegister<F> {
    /// `len` zeros.
    pub fn new(len: usize) -> Self {
        assert!(len >= 1, "a shift register holds at least one word");
        ShiftRegister {
            buf: vec![F::ZERO; SLACK + len],
            at: SLACK,
            len,
        }
    }

    /// Word[i] := Word[i - 1] for i = len - 1 down to 1; Word[0] := x.
    #[inline]
    pub fn push(&mut self, x: F) {
        if self.at == 0 {
            // Words 0 .. len - 2 become words 1 .. len - 1 at the back; the last one drops.
            self.buf.copy_within(..self.len - 1, SLACK + 1);
            self.at = SLACK + 1;
        }
        self.at -= 1;
        self.buf[self.at] = x;
    }

    /// The words, newest first.
    #[inline]
    pub fn words(&self) -> &[F] {
        &self.buf[self.at..self.at + self.len]
    }

    /// Sets every word to zero.
    pub fn clear(&mut self) {
        let (at, len) = (self.at, self.len);
        self.buf[at..at + len].fill(F::ZERO);
    }

    /// The number of words.
    #[inline]
    pub fn size(&self) -> usize {
        self.len
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against a Vec shifted as the ST shifts it, across several copies to the back.
    #[test]
    fn pushes_shift_as_the_st_does() {
        for len in [1, 2, 5, 32] {
            let mut reg = ShiftRegister::<f64>::new(len);
            let mut st = vec![0.0; len];
            for k in 0..3 * SLACK + 7 {
                let x = k as f64 * 0.5 - 3.0;
                reg.push(x);
                st.copy_within(..len - 1, 1);
                st[0] = x;
                assert_eq!(reg.words(), &st[..], "len {len}, push {k}");
                if k == SLACK + 3 {
                    reg.clear();
                    st.fill(0.0);
                    assert_eq!(reg.words(), &st[..]);
                }
            }
        }
    }
}
