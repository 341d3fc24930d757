//! Which compiled copy of the hot loops runs (issue 5): the force evaluation and the solver's
//! substep loops are each compiled portably, with AVX2 and with AVX-512, and the copy is taken
//! at run time from what the CPU has. The copies give the same bits: they differ only in the
//! width of their vectors and their masks (no FMA is enabled, and Rust contracts no
//! multiply-add by itself), which the tests check copy against copy.

/// A compiled copy of the hot loops, by the instruction set it may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Baseline x86-64 (SSE2), or whatever the target has.
    Portable,
    /// AVX2.
    Avx2,
    /// AVX-512 F, DQ and VL, with AVX2 (measured 6–10 % faster than the AVX2 copy on a Zen 5
    /// host in session 22, docs/performance.md).
    Avx512,
}

impl Isa {
    /// Whether this CPU can run the copy.
    #[inline]
    pub fn available(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The copy that runs when `self` is asked for: `self` where the CPU has it, else the
    /// next narrower one it has.
    #[inline]
    pub fn usable(self) -> Isa {
        match self {
            Isa::Avx512 if Isa::Avx512.available() => Isa::Avx512,
            Isa::Avx512 | Isa::Avx2 if Isa::Avx2.available() => Isa::Avx2,
            _ => Isa::Portable,
        }
    }

    /// The widest copy this CPU runs.
    #[inline]
    pub fn best() -> Isa {
        Isa::Avx512.usable()
    }
}

#[cfg(test)]
mod tests {
    use super::Isa;

    #[test]
    fn usable_copies_fall_back_to_narrower_ones() {
        assert_eq!(Isa::Portable.usable(), Isa::Portable);
        assert!(Isa::Avx2.usable() == Isa::Avx2 || !Isa::Avx2.available());
        assert!(Isa::best().available());
        if !Isa::Avx512.available() {
            assert_eq!(Isa::Avx512.usable(), Isa::Avx2.usable());
        }
    }
}
