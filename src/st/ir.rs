//! The checked, lowered form the evaluator runs: types with precomputed layouts, and statements
//! and expressions whose every variable access is a slot offset (no names at run time).
//!
//! Storage is a flat `Vec<u64>` of slots. Every elementary value takes one slot, encoded as:
//! BOOL 0/1; signed integers sign-extended to 64 bits; unsigned integers and bit strings
//! zero-extended; REAL the f32 bit pattern; LREAL the f64 bit pattern; enumerations the ordinal.
//! A VAR_IN_OUT takes one slot holding the absolute slot address of the bound variable.

use super::ast::VarKind;
use super::diag::Span;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ElemTy {
    Bool,
    SInt,
    Int,
    DInt,
    LInt,
    USInt,
    UInt,
    UDInt,
    ULInt,
    Byte,
    Word,
    DWord,
    Real,
    LReal,
    /// An enumeration type (index into `Program::enums`).
    Enum(u32),
}

pub const ELEMENTARY: &[(&str, ElemTy)] = &[
    ("BOOL", ElemTy::Bool),
    ("SINT", ElemTy::SInt),
    ("INT", ElemTy::Int),
    ("DINT", ElemTy::DInt),
    ("LINT", ElemTy::LInt),
    ("USINT", ElemTy::USInt),
    ("UINT", ElemTy::UInt),
    ("UDINT", ElemTy::UDInt),
    ("ULINT", ElemTy::ULInt),
    ("BYTE", ElemTy::Byte),
    ("WORD", ElemTy::Word),
    ("DWORD", ElemTy::DWord),
    ("REAL", ElemTy::Real),
    ("LREAL", ElemTy::LReal),
];

pub fn elementary(name: &str) -> Option<ElemTy> {
    ELEMENTARY
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|&(_, t)| t)
}

impl ElemTy {
    /// Range of an integer or bit-string type (BOOL counts as 0..1).
    pub fn int_range(self) -> Option<(i128, i128)> {
        Some(match self {
            ElemTy::Bool => (0, 1),
            ElemTy::SInt => (i8::MIN as i128, i8::MAX as i128),
            ElemTy::Int => (i16::MIN as i128, i16::MAX as i128),
            ElemTy::DInt => (i32::MIN as i128, i32::MAX as i128),
            ElemTy::LInt => (i64::MIN as i128, i64::MAX as i128),
            ElemTy::USInt | ElemTy::Byte => (0, u8::MAX as i128),
            ElemTy::UInt | ElemTy::Word => (0, u16::MAX as i128),
            ElemTy::UDInt | ElemTy::DWord => (0, u32::MAX as i128),
            ElemTy::ULInt => (0, u64::MAX as i128),
            _ => return None,
        })
    }
    /// ANY_INT: the arithmetic integer types.
    pub fn is_int(self) -> bool {
        matches!(
            self,
            ElemTy::SInt
                | ElemTy::Int
                | ElemTy::DInt
                | ElemTy::LInt
                | ElemTy::USInt
                | ElemTy::UInt
                | ElemTy::UDInt
                | ElemTy::ULInt
        )
    }
    pub fn is_signed(self) -> bool {
        matches!(
            self,
            ElemTy::SInt | ElemTy::Int | ElemTy::DInt | ElemTy::LInt
        )
    }
    /// ANY_BIT without BOOL.
    pub fn is_bits(self) -> bool {
        matches!(self, ElemTy::Byte | ElemTy::Word | ElemTy::DWord)
    }
    pub fn is_real(self) -> bool {
        matches!(self, ElemTy::Real | ElemTy::LReal)
    }
    /// Integer-valued types (integers, bit strings, BOOL) that decode to an i128.
    pub fn is_integral(self) -> bool {
        self.int_range().is_some()
    }
    pub fn name(self) -> &'static str {
        ELEMENTARY
            .iter()
            .find(|(_, t)| *t == self)
            .map_or("enumeration", |(n, _)| n)
    }
}

/// Decode an integral slot value.
#[inline]
pub fn decode_int(ty: ElemTy, raw: u64) -> i128 {
    if ty.is_signed() {
        raw as i64 as i128
    } else {
        raw as i128
    }
}

/// Encode an integral value, or `None` if it does not fit the type.
#[inline]
pub fn encode_int(ty: ElemTy, v: i128) -> Option<u64> {
    let (lo, hi) = ty.int_range()?;
    if v < lo || v > hi {
        return None;
    }
    Some(if ty.is_signed() {
        v as i64 as u64
    } else {
        v as u64
    })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ty {
    Elem(ElemTy),
    Struct(u32),
    Array(u32),
    /// A FUNCTION_BLOCK or PROGRAM instance (index into `Program::pous`).
    Fb(u32),
}

#[derive(Clone, Debug, PartialEq)]
pub enum RInit {
    Scalar(u64),
    /// Runs of (repeat count, element initialiser); `None` leaves the default.
    Array(Vec<(u32, Option<RInit>)>),
    Struct(Vec<(u32, RInit)>),
}

#[derive(Clone, Debug)]
pub struct FieldDef {
    pub name: String,
    pub ty: Ty,
    pub off: u32,
    pub init: Option<RInit>,
}

#[derive(Clone, Debug)]
pub struct StructDef {
    pub name: String,
    pub fields: Vec<FieldDef>,
    pub size: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ArrayDef {
    /// (lower bound, length) per dimension.
    pub dims: Vec<(i64, u32)>,
    pub elem: Ty,
    pub elem_size: u32,
    pub size: u32,
}

#[derive(Clone, Debug)]
pub struct EnumDef {
    pub name: String,
    pub values: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PouKind {
    Function,
    FunctionBlock,
    Program,
}

#[derive(Clone, Debug)]
pub struct VarDef {
    pub name: String,
    pub kind: VarKind,
    pub ty: Ty,
    pub off: u32,
    pub init: Option<RInit>,
    pub constant: bool,
    pub retain: bool,
}

#[derive(Clone, Debug)]
pub struct PouDef {
    pub name: String,
    pub kind: PouKind,
    pub vars: Vec<VarDef>,
    /// Frame size in slots.
    pub size: u32,
    /// Return value slot and type of a FUNCTION.
    pub ret: Option<(u32, ElemTy)>,
    pub body: Vec<RStmt>,
    /// Indices into `vars` of the VAR_TEMP variables (re-initialised on every call).
    pub temps: Vec<u32>,
    /// The initial image of the VAR_TEMP variables: (frame offset, slots), contiguous runs
    /// merged, copied in on every call.
    pub temp_image: Vec<(u32, Vec<u64>)>,
    /// The same runs filled with garbage, two patterns for alternate calls, copied in instead
    /// of `temp_image` when temporaries are undefined ([`super::Machine::set_undefined_temps`]).
    pub temp_garbage: [Vec<(u32, Vec<u64>)>; 2],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IOp {
    Add,
    Sub,
    Mul,
    Div,
    Mod,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum COp {
    Eq,
    Ne,
    Lt,
    Gt,
    Le,
    Ge,
}

impl COp {
    /// `<`, `>`, `<=`, `>=`: the IEEE signalling predicates (invalid on a NaN operand); `=` and
    /// `<>` are quiet.
    pub fn is_ordered(self) -> bool {
        !matches!(self, COp::Eq | COp::Ne)
    }
    pub fn text(self) -> &'static str {
        match self {
            COp::Eq => "=",
            COp::Ne => "<>",
            COp::Lt => "<",
            COp::Gt => ">",
            COp::Le => "<=",
            COp::Ge => ">=",
        }
    }
}

/// How two slot values of one type compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumK {
    F32,
    F64,
    Int(ElemTy),
    /// BOOL and enumerations: compare the raw slot.
    Raw,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StdOp {
    AbsF32,
    AbsF64,
    AbsInt(ElemTy),
    SqrtF32,
    SqrtF64,
    /// EXPT(real, real) = powf.
    ExptF32,
    ExptF64,
    /// EXPT(real, integer) = powi (exponent must fit DINT).
    ExptF32I(ElemTy),
    ExptF64I(ElemTy),
    Min(NumK),
    Max(NumK),
    Limit(NumK),
    Sel,
    /// TRUNC(real) -> DINT, toward zero.
    TruncF32,
    TruncF64,
}

/// Where an array index comes from.
#[derive(Clone, Debug)]
pub enum IndexSrc {
    /// A plain frame variable (the common `a[i]`): read directly.
    Var(u32),
    Expr(RExpr),
}

#[derive(Clone, Debug)]
pub struct IndexTerm {
    pub src: IndexSrc,
    pub ty: ElemTy,
    pub lo: i64,
    pub len: u32,
    pub stride: u32,
    pub span: Span,
}

/// A DINT index read from a frame variable plus a constant (`a[i]`, `a[i - 1]`, `a[K + i]`),
/// bounds-checked against one dimension.
#[derive(Clone, Debug)]
pub struct FastIdx {
    /// Frame offset of the DINT index variable.
    pub var: u32,
    pub add: i64,
    /// The index expression as written, evaluated only when `var + add` does not fit DINT so
    /// that it traps exactly as the general path would.
    pub orig: Option<Box<RExpr>>,
    pub lo: i64,
    pub len: u32,
    pub stride: u32,
    pub span: Span,
}

/// An array element addressed by one or two [`FastIdx`] terms.
#[derive(Clone, Debug)]
pub struct FastPlace {
    pub root: Root,
    pub off: u32,
    pub a: FastIdx,
    pub b: Option<FastIdx>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Root {
    /// Relative to the running frame's base.
    Frame,
    /// Through the VAR_IN_OUT pointer stored at this frame offset.
    Deref(u32),
    /// Absolute: a VAR_GLOBAL (globals sit at the start of a machine's memory).
    Global,
}

#[derive(Clone, Debug)]
pub struct RPlace {
    pub root: Root,
    pub off: u32,
    pub idx: Vec<IndexTerm>,
}

/// The spans of a fused `a + b * c`: the whole addition (or subtraction), then the product.
pub type FusedSpans = [Span; 2];

#[derive(Clone, Debug)]
pub enum RExpr {
    Const(u64),
    /// A frame slot without indexing.
    Load(u32),
    LoadPlace(Box<RPlace>),
    LoadFast(Box<FastPlace>),
    /// Real arithmetic, each with the span of the operation (named when it raises an IEEE
    /// exception, see [`super::eval`]).
    AddF64(Box<RExpr>, Box<RExpr>, Span),
    SubF64(Box<RExpr>, Box<RExpr>, Span),
    MulF64(Box<RExpr>, Box<RExpr>, Span),
    DivF64(Box<RExpr>, Box<RExpr>, Span),
    /// `a + b * c` and `a - b * c`, each operation rounded (no fused multiply-add).
    AddMulF64(Box<[RExpr; 3]>, FusedSpans),
    SubMulF64(Box<[RExpr; 3]>, FusedSpans),
    /// `b * c + a`, operands evaluated in the order b, c, a.
    MulAddF64(Box<[RExpr; 3]>, FusedSpans),
    AddMulF32(Box<[RExpr; 3]>, FusedSpans),
    SubMulF32(Box<[RExpr; 3]>, FusedSpans),
    MulAddF32(Box<[RExpr; 3]>, FusedSpans),
    AddF32(Box<RExpr>, Box<RExpr>, Span),
    SubF32(Box<RExpr>, Box<RExpr>, Span),
    MulF32(Box<RExpr>, Box<RExpr>, Span),
    DivF32(Box<RExpr>, Box<RExpr>, Span),
    /// DINT `+` / `-` with overflow check.
    AddDInt(Box<RExpr>, Box<RExpr>, Span),
    SubDInt(Box<RExpr>, Box<RExpr>, Span),
    CmpF64(COp, Box<RExpr>, Box<RExpr>, Span),
    CmpF32(COp, Box<RExpr>, Box<RExpr>, Span),
    /// Signed integers up to LINT, compared as i64.
    CmpI64(COp, Box<RExpr>, Box<RExpr>),
    NegF64(Box<RExpr>),
    NegF32(Box<RExpr>),
    BinInt(IOp, ElemTy, Box<RExpr>, Box<RExpr>, Span),
    NegInt(ElemTy, Box<RExpr>, Span),
    Cmp(COp, NumK, Box<RExpr>, Box<RExpr>),
    /// Bitwise on the raw slots (BOOL and bit strings).
    And(Box<RExpr>, Box<RExpr>),
    Or(Box<RExpr>, Box<RExpr>),
    Xor(Box<RExpr>, Box<RExpr>),
    /// Complement within the type's width (BOOL: logical NOT).
    Not(ElemTy, Box<RExpr>),
    Conv(ElemTy, ElemTy, Box<RExpr>, Span),
    Std(StdOp, Vec<RExpr>, Span),
    Call(Box<RCall>),
}

#[derive(Clone, Debug)]
pub struct RCall {
    pub pou: u32,
    /// The instance of a FUNCTION_BLOCK; `None` for a FUNCTION (static frame).
    pub instance: Option<RPlace>,
    /// Elementary inputs: (frame offset, value).
    pub inputs: Vec<(u32, RExpr)>,
    /// Aggregate inputs copied in: (frame offset, source, size).
    pub agg_inputs: Vec<(u32, RPlace, u32)>,
    /// VAR_IN_OUT bindings: (pointer slot offset, bound place).
    pub in_outs: Vec<(u32, RPlace)>,
    /// Output bindings `Out => place`: (frame offset, target, size).
    pub outputs: Vec<(u32, RPlace, u32)>,
    pub span: Span,
}

/// One CASE arm: inclusive label ranges and the statements to run.
pub type CaseArm = (Vec<(i128, i128)>, Vec<RStmt>);

#[derive(Clone, Debug)]
pub enum RStmt {
    /// Store into a frame slot without indexing.
    StoreLocal(u32, RExpr),
    Store(RPlace, RExpr),
    StoreFast(Box<FastPlace>, RExpr),
    /// Aggregate assignment.
    Copy {
        dst: RPlace,
        src: RPlace,
        size: u32,
    },
    Call(RCall),
    If {
        arms: Vec<(RExpr, Vec<RStmt>)>,
        els: Vec<RStmt>,
    },
    Case {
        sel: RExpr,
        ty: ElemTy,
        arms: Vec<CaseArm>,
        els: Vec<RStmt>,
    },
    For {
        var: u32,
        ty: ElemTy,
        from: RExpr,
        to: RExpr,
        by: Option<RExpr>,
        body: Vec<RStmt>,
        span: Span,
    },
    /// A FOR over a DINT control variable with a constant non-zero step.
    ForDInt {
        var: u32,
        from: RExpr,
        to: RExpr,
        step: i64,
        body: Vec<RStmt>,
    },
    While(RExpr, Vec<RStmt>),
    Repeat(Vec<RStmt>, RExpr),
    /// Frame slot to frame slot: `dst := src` (set by [`super::unroll::peephole`], like the
    /// three below, after every other pass).
    Move(u32, u32),
    /// `dst := a + b * c` over LREAL frame slots (dst, a, b, c), two roundings.
    AddMulF64(u32, [u32; 3], FusedSpans),
    /// `dst := a - b * c` over LREAL frame slots.
    SubMulF64(u32, [u32; 3], FusedSpans),
    /// The REAL forms of the two above.
    AddMulF32(u32, [u32; 3], FusedSpans),
    SubMulF32(u32, [u32; 3], FusedSpans),
    /// Statements run in order: an unrolled loop (flattened into the enclosing list where
    /// the checker builds one).
    Seq(Vec<RStmt>),
    Exit,
    Return,
}

/// Every type and POU of a checked compilation unit.
#[derive(Clone, Debug, Default)]
pub struct Tables {
    pub structs: Vec<StructDef>,
    pub arrays: Vec<ArrayDef>,
    pub enums: Vec<EnumDef>,
    pub pous: Vec<PouDef>,
    /// Upper-cased type name -> type (STRUCTs, enumerations, aliases, FUNCTION_BLOCKs, PROGRAMs).
    pub types: std::collections::HashMap<String, Ty>,
    /// Upper-cased FUNCTION name -> index into `pous`.
    pub funcs: std::collections::HashMap<String, u32>,
    /// Type names in declaration order, as spelled.
    pub type_order: Vec<String>,
    /// VAR_GLOBAL variables; `off` is the absolute slot address.
    pub globals: Vec<VarDef>,
    /// Slots of all globals.
    pub globals_size: u32,
}

impl Tables {
    pub fn size_of(&self, ty: Ty) -> u32 {
        match ty {
            Ty::Elem(_) => 1,
            Ty::Struct(i) => self.structs[i as usize].size,
            Ty::Array(i) => self.arrays[i as usize].size,
            Ty::Fb(i) => self.pous[i as usize].size,
        }
    }

    pub fn elem_name(&self, t: ElemTy) -> String {
        match t {
            ElemTy::Enum(i) => self.enums[i as usize].name.clone(),
            other => other.name().to_string(),
        }
    }

    pub fn ty_name(&self, ty: Ty) -> String {
        match ty {
            Ty::Elem(t) => self.elem_name(t),
            Ty::Struct(i) => self.structs[i as usize].name.clone(),
            Ty::Fb(i) => self.pous[i as usize].name.clone(),
            Ty::Array(i) => {
                let a = &self.arrays[i as usize];
                let dims: Vec<String> = a
                    .dims
                    .iter()
                    .map(|&(lo, len)| format!("{}..{}", lo, lo + len as i64 - 1))
                    .collect();
                format!("ARRAY[{}] OF {}", dims.join(", "), self.ty_name(a.elem))
            }
        }
    }
}
