//! Which compiled copy of the hot loops runs (issue 5): the force evaluation and the solver's
//! substep loops are each compiled portably, with AVX2 and with AVX-512, and the copy is taken
//! at run time from what the CPU has. The copies give the same bits: they differ only in the
//! width of their vectors and their masks (no FMA is enabled, and Rust contracts no
//! multiply-add by itself), which the tests check copy against copy.
//!
//! AVX-512 is taken by default only where it was measured faster than AVX2: on AMD's family
//! 1Ah (Zen 5) and later, −7 % (production) and −10 % (thesis mode) in session 22. On a Zen 4
//! host (family 19h, session 11) an AVX-512 copy of the evaluation was 6–8 % slower, and on an
//! Intel host (sessions 3 and 7) no faster with 512-bit vectors (docs/performance.md), so
//! those take the AVX2 copy. The environment variable [`ISA_ENV`] overrides the choice.

use std::sync::OnceLock;

/// Environment variable that overrides the default choice of [`Isa::best`]: `portable`,
/// `avx2` or `avx512` (any case; each falls back to a narrower copy where the CPU lacks it).
/// Other values are ignored. Read once per process, at the first model built.
pub const ISA_ENV: &str = "IDLE_RATTLE_ISA";

/// A compiled copy of the hot loops, by the instruction set it may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Baseline x86-64 (SSE2), or whatever the target has.
    Portable,
    /// AVX2.
    Avx2,
    /// AVX-512 F, DQ and VL, with AVX2 (measured 7–10 % faster than the AVX2 copy on a Zen 5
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

    /// The copy that runs: [`ISA_ENV`]'s where it is set to a copy's name, else AVX-512 where
    /// the CPU has it and it was measured to pay (see the module's documentation), else the
    /// widest the CPU has. Found once per process.
    pub fn best() -> Isa {
        static BEST: OnceLock<Isa> = OnceLock::new();
        *BEST.get_or_init(|| Isa::chosen(std::env::var(ISA_ENV).ok().as_deref()))
    }

    /// [`Isa::best`] for the value of [`ISA_ENV`] (`None`: not set).
    fn chosen(request: Option<&str>) -> Isa {
        let asked = match request.map(|r| r.trim().to_ascii_lowercase()).as_deref() {
            Some("portable") => Some(Isa::Portable),
            Some("avx2") => Some(Isa::Avx2),
            Some("avx512") => Some(Isa::Avx512),
            _ => None,
        };
        asked
            .unwrap_or(if avx512_pays() {
                Isa::Avx512
            } else {
                Isa::Avx2
            })
            .usable()
    }

    /// The name [`ISA_ENV`] takes for the copy.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
}

/// Whether the CPU is one where the AVX-512 copy was measured faster than the AVX2 one: AMD,
/// family 1Ah (Zen 5) or later (full-width 512-bit units; Zen 4, family 19h, splits them).
fn avx512_pays() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // CPUID leaves 0 (vendor) and 1 (family): every x86-64 CPU has both.
        #[allow(unused_unsafe)]
        // SAFETY: CPUID is available on every x86-64 CPU (and a safe function in newer Rust).
        let (vendor, signature) = unsafe {
            (
                std::arch::x86_64::__cpuid(0),
                std::arch::x86_64::__cpuid(1).eax,
            )
        };
        let amd = (vendor.ebx, vendor.edx, vendor.ecx) == (0x6874_7541, 0x6974_6e65, 0x444d_4163);
        let base = (signature >> 8) & 0xf;
        let family = if base == 0xf {
            base + ((signature >> 20) & 0xff)
        } else {
            base
        };
        amd && family >= 0x1a
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::{avx512_pays, Isa};

    /// The override by name (any case, surrounding blanks ignored), and the default for no or
    /// an unknown name.
    #[test]
    fn the_environment_override_names_a_copy() {
        for (name, isa) in [
            ("portable", Isa::Portable),
            ("AVX2", Isa::Avx2),
            (" avx512 ", Isa::Avx512),
        ] {
            assert_eq!(Isa::chosen(Some(name)), isa.usable(), "{name:?}");
            assert_eq!(isa.name(), name.trim().to_ascii_lowercase());
        }
        let default = Isa::chosen(None);
        assert_eq!(Isa::chosen(Some("sse9")), default);
        assert_eq!(Isa::chosen(Some("")), default);
        assert!(default == Isa::Avx512 || default == Isa::Avx2.usable());
        assert_eq!(
            default == Isa::Avx512,
            avx512_pays() && Isa::Avx512.available()
        );
    }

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
