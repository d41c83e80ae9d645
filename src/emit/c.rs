//! C function blocks: `<Prefix>.h` and `<Prefix>.c`, plain C99 in the B&R ANSI C calling
//! convention (every block is a struct and `void Name(struct Name* inst)`; inputs and outputs are
//! members, VAR_IN_OUT is a pointer member).
//!
//! The member tables below are the single description of every block's interface and state: the
//! header template prints the struct declarations from them, and [`dump_items`] expands them into
//! the (ST path, C expression) pairs the test driver prints, so both follow one list.

use askama::Template;

use crate::params::RealKind;
use crate::plan::{ERR_NONE, ERROR_CODES, Plan, STATE_DISABLED, STATE_LEARNING, STATE_MONITORING};

/// The C type of a member, which decides how the driver prints it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// REAL/LREAL: `float` or `double`, printed by bit pattern.
    Real,
    /// DINT: `int32_t`, printed sign-extended.
    Dint,
    /// UDINT: `uint32_t`.
    Udint,
    /// BOOL: C99 `bool`, printed 0/1.
    Bool,
    /// An instance of another block (the monitor's `Diff` and `Oriv`).
    Block(BlockId),
    /// A pointer to the shared buffer (VAR_IN_OUT); never printed.
    BufferRef,
}

/// The generated blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockId {
    /// `<P>_Buffer`.
    Buffer,
    /// `<P>_Diff`.
    Diff,
    /// `<P>_Oriv`.
    Oriv,
    /// `<P>_Sampler`.
    Sampler,
    /// `<P>_Monitor`.
    Monitor,
}

/// The IEC variable section a member belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// VAR_INPUT.
    Input,
    /// VAR_IN_OUT.
    InOut,
    /// VAR_OUTPUT.
    Output,
    /// VAR RETAIN.
    Retain,
    /// VAR (internal state).
    Var,
    /// A member of a plain STRUCT.
    Field,
}

impl Section {
    fn title(self) -> &'static str {
        match self {
            Section::Input => "VAR_INPUT",
            Section::InOut => "VAR_IN_OUT",
            Section::Output => "VAR_OUTPUT",
            Section::Retain => "VAR RETAIN (keep in retentive memory)",
            Section::Var => "VAR (internal state)",
            Section::Field => "",
        }
    }
}

/// An array dimension of a member, printed as its size macro.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// n.
    Order,
    /// m.
    Instruments,
    /// D + 1.
    TauLen,
    /// D + m + 1.
    Window,
    /// 2.
    Banks,
    /// N.
    BufferSize,
}

impl Dim {
    /// The macro's suffix after `<PREFIX>_`.
    pub fn macro_suffix(self) -> &'static str {
        match self {
            Dim::Order => "ORDER",
            Dim::Instruments => "INSTRUMENTS",
            Dim::TauLen => "TAU_LEN",
            Dim::Window => "WINDOW",
            Dim::Banks => "BANKS",
            Dim::BufferSize => "BUFFER_SIZE",
        }
    }

    /// The size in this plan.
    pub fn size(self, plan: &Plan) -> usize {
        match self {
            Dim::Order => plan.n,
            Dim::Instruments => plan.m,
            Dim::TauLen => plan.tau_len,
            Dim::Window => plan.window,
            Dim::Banks => 2,
            Dim::BufferSize => plan.params.buffer,
        }
    }
}

/// One struct member: its ST name, type, array sizes and meaning.
#[derive(Clone, Copy, Debug)]
pub struct Member {
    /// Section.
    pub section: Section,
    /// The ST name, also the C member name.
    pub name: &'static str,
    /// The type.
    pub kind: Kind,
    /// Array dimensions, outermost first.
    pub dims: &'static [Dim],
    /// One-line description.
    pub doc: &'static str,
}

impl Member {
    /// Whether the member is part of the compared state: not the inputs, and not the sample
    /// banks (inputs copied verbatim, compared through their effect).
    pub fn dumped(&self) -> bool {
        !matches!(self.section, Section::Input | Section::InOut)
            && !self.dims.contains(&Dim::BufferSize)
    }
}

/// Names and constants the tables and templates share.
struct Ctx {
    upper: String,
}

impl Ctx {
    fn new(plan: &Plan) -> Self {
        Ctx {
            upper: plan.params.name.to_uppercase(),
        }
    }

    fn mac(&self, what: &str) -> String {
        format!("{}_{what}", self.upper)
    }
}

/// A member table row: section, name, type, dimensions, description.
type Row = (Section, &'static str, Kind, &'static [Dim], &'static str);

/// The members of a block, in declaration order.
pub fn members(block: BlockId) -> Vec<Member> {
    rows(block)
        .iter()
        .map(|&(section, name, kind, dims, doc)| Member {
            section,
            name,
            kind,
            dims,
            doc,
        })
        .collect()
}

#[rustfmt::skip]
fn rows(block: BlockId) -> &'static [Row] {
    use Dim::*;
    use Kind::*;
    use Section::*;
    match block {
        BlockId::Buffer => &[
            (Field, "Sample", Real, &[Banks, BufferSize], "torque samples per bank"),
            (Field, "Boundary", Bool, &[Banks, BufferSize], "segment-boundary flags"),
            (Field, "Full", Bool, &[Banks], "TRUE: complete, belongs to the monitor"),
            (Field, "Overruns", Udint, &[], "times the next bank was still full (saturating)"),
            (Field, "Dropped", Udint, &[], "samples dropped waiting for the monitor (saturating)"),
        ],
        BlockId::Diff => &[
            (Input, "X", Real, &[], "torque sample"),
            (Input, "Boundary", Bool, &[], "TRUE on the first sample of a segment"),
            (Output, "Y", Real, &[], "the D-th difference (0 while not valid)"),
            (Output, "Valid", Bool, &[], "Y is a valid difference"),
            (Var, "Tau", Real, &[TauLen], "tau(t) .. tau(t - D), newest first"),
            (Var, "Run", Dint, &[], "samples since the segment start, at most D + 1"),
        ],
        BlockId::Oriv => &[
            (Input, "Restart", Bool, &[], "TRUE: reset the whole state first"),
            (Input, "Y", Real, &[], "the difference y(t)"),
            (Input, "Valid", Bool, &[], "y(t) is valid; FALSE empties the window"),
            (Output, "Theta", Real, &[Order], "the estimate [a1 .. an]"),
            (Output, "Updates", Udint, &[], "updates since the last restart"),
            (Output, "Fault", Bool, &[], "det(S) zero or not finite; no updates until Restart"),
            (Var, "History", Real, &[Window], "y(t) .. y(t - D - m), newest first"),
            (Var, "Run", Dint, &[], "consecutive valid y, at most D + m + 1"),
            (Var, "Cov", Real, &[Order, Order], "covariance P, n x n"),
            (Var, "Rzphi", Real, &[Instruments, Order], "R = sum z phi^T, m x n"),
            (Var, "Rzy", Real, &[Instruments], "rho = sum z y, m"),
        ],
        BlockId::Sampler => &[
            (Input, "Enable", Bool, &[], "FALSE: writing restarts at the bank's start"),
            (Input, "Torque", Real, &[], "the torque sample of this cycle"),
            (Input, "Boundary", Bool, &[], "TRUE on a segment's first sample (FALSE if unwired)"),
            (InOut, "Buf", BufferRef, &[], "the double buffer shared with the monitor"),
            (Output, "Overrun", Bool, &[], "dropping samples: the next bank is still full"),
            (Var, "Bank", Dint, &[], "the bank being written (0 or 1)"),
            (Var, "Pos", Dint, &[], "the next index in that bank"),
        ],
        BlockId::Monitor => &[
            (Input, "Enable", Bool, &[], "runs while TRUE"),
            (Input, "Threshold", Real, &[], "NRMSE threshold, finite and > 0"),
            (Input, "Acknowledge", Bool, &[], "rising edge: clears the latched fault"),
            (Input, "Relearn", Bool, &[], "rising edge: learns a new reference"),
            (Input, "LoadReference", Bool, &[], "rising edge: takes ExtReference"),
            (Input, "ExtReference", Real, &[Order], "an externally stored reference"),
            (InOut, "Buf", BufferRef, &[], "the double buffer shared with the sampler"),
            (Output, "Valid", Bool, &[], "enabled, no error, a model exists"),
            (Output, "Busy", Bool, &[], "enabled and working"),
            (Output, "Error", Bool, &[], "an error is present, see ErrorID"),
            (Output, "ErrorID", Dint, &[], "the error code, 0 when none"),
            (Output, "State", Dint, &[], "0 disabled, 1 learning, 2 monitoring"),
            (Output, "ModelCount", Udint, &[], "models identified (saturating)"),
            (Output, "Model", Real, &[Order], "the last model theta"),
            (Output, "ReferenceModel", Real, &[Order], "the reference model"),
            (Output, "ReferenceValid", Bool, &[], "the reference is complete"),
            (Output, "Indices", Real, &[Order], "|theta_i - ref_i| / |ref_i|"),
            (Output, "Nrmse", Real, &[], "NRMSE of the last model"),
            (Output, "Fault", Bool, &[], "the latched fault"),
            (Output, "Overruns", Udint, &[], "overrun events of the sampler"),
            (Output, "Dropped", Udint, &[], "samples the sampler dropped"),
            (Output, "Updates", Udint, &[], "ORIV updates in the last model"),
            (Retain, "RefModel", Real, &[Order], "the reference"),
            (Retain, "RefSum", Real, &[Order], "sum of the learning models so far"),
            (Retain, "RefCount", Dint, &[], "learning models so far"),
            (Retain, "RefValid", Bool, &[], "the reference is complete"),
            (Retain, "Latched", Bool, &[], "the latched fault"),
            (Var, "Diff", Block(BlockId::Diff), &[], "the differencer"),
            (Var, "Oriv", Block(BlockId::Oriv), &[], "the ORIV estimator"),
            (Var, "Bank", Dint, &[], "the bank being processed (0 or 1)"),
            (Var, "Pos", Dint, &[], "the next sample of that bank"),
            (Var, "Above", Dint, &[], "consecutive models above Threshold, at most C"),
            (Var, "ErrorCode", Dint, &[], "the current error code"),
            (Var, "AckPrev", Bool, &[], "Acknowledge of the previous call"),
            (Var, "RelearnPrev", Bool, &[], "Relearn of the previous call"),
            (Var, "LoadPrev", Bool, &[], "LoadReference of the previous call"),
        ],
    }
}

/// The C name of a block.
pub fn block_name(plan: &Plan, block: BlockId) -> &str {
    let names = &plan.names;
    match block {
        BlockId::Buffer => &names.buffer,
        BlockId::Diff => &names.diff,
        BlockId::Oriv => &names.oriv,
        BlockId::Sampler => &names.sampler,
        BlockId::Monitor => &names.monitor,
    }
}

/// The C float type of the plan.
pub fn real_type(kind: RealKind) -> &'static str {
    match kind {
        RealKind::Lreal => "double",
        RealKind::Real => "float",
    }
}

/// A real literal in shortest round-trip form, rounded to the plan's type first, with `f` for
/// float. Rust's `{:?}` prints the shortest digits that read back to the same value and always
/// keeps a decimal point or an exponent, so the literal is a floating constant in C.
pub fn real_literal(x: f64, kind: RealKind) -> String {
    let text = match kind {
        RealKind::Lreal => format!("{x:?}"),
        RealKind::Real => format!("{:?}f", x as f32),
    };
    debug_assert!(text.contains('.') || text.contains('e'));
    text
}

/// One printed value of the test driver: ST path, the driver's print function, C expression.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DumpItem {
    /// The path as native's `Dump` names it (`Oriv.P[0,1]`).
    pub path: String,
    /// `put_real`, `put_dint`, `put_udint` or `put_bool`.
    pub put: &'static str,
    /// The C lvalue (`m->Oriv.P[0][1]`).
    pub expr: String,
}

/// Expands the dumped members of `block` under ST prefix `path` and C prefix `expr`.
pub fn dump_items(plan: &Plan, block: BlockId, path: &str, expr: &str, out: &mut Vec<DumpItem>) {
    for m in members(block).into_iter().filter(Member::dumped) {
        let put = match m.kind {
            Kind::Real => "put_real",
            Kind::Dint => "put_dint",
            Kind::Udint => "put_udint",
            Kind::Bool => "put_bool",
            Kind::Block(inner) => {
                let (p, e) = (format!("{path}{}.", m.name), format!("{expr}{}.", m.name));
                dump_items(plan, inner, &p, &e, out);
                continue;
            }
            Kind::BufferRef => continue,
        };
        let mut index: Vec<Vec<usize>> = vec![vec![]];
        for dim in m.dims {
            let size = dim.size(plan);
            index = index
                .into_iter()
                .flat_map(|prefix| {
                    (0..size).map(move |i| {
                        let mut v = prefix.clone();
                        v.push(i);
                        v
                    })
                })
                .collect();
        }
        for ix in index {
            let (st, c) = if ix.is_empty() {
                (String::new(), String::new())
            } else {
                let st: Vec<String> = ix.iter().map(usize::to_string).collect();
                let c: String = ix.iter().map(|i| format!("[{i}]")).collect();
                (format!("[{}]", st.join(",")), c)
            };
            out.push(DumpItem {
                path: format!("{path}{}{st}", m.name),
                put,
                expr: format!("{expr}{}{c}", m.name),
            });
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Views
// ---------------------------------------------------------------------------------------------

/// A `#define` line.
pub struct Define {
    name: String,
    value: String,
    doc: String,
}

/// A declared struct member.
pub struct MemberView {
    decl: String,
    doc: &'static str,
}

/// A group of members under one section comment.
pub struct SectionView {
    title: &'static str,
    members: Vec<MemberView>,
}

/// A block's struct (and function, unless it is the buffer).
pub struct BlockView {
    name: String,
    doc: String,
    sections: Vec<SectionView>,
    function: bool,
}

/// A parameter line of the header comment.
pub struct ParamLine {
    name: &'static str,
    value: String,
}

/// A row of the error table, its meaning wrapped into comment lines.
pub struct ErrorRow {
    define: String,
    code: String,
    meaning: Vec<String>,
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(line) if line.len() + 1 + word.len() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// One term `op factor Tau[index]` of the difference.
pub struct Term {
    op: &'static str,
    factor: String,
    index: usize,
}

/// Values shared by both files.
pub struct Common {
    prefix: String,
    upper: String,
    version: &'static str,
    real: &'static str,
    real_name: &'static str,
    zero: String,
    one: String,
    fabs: &'static str,
    sqrt: &'static str,
    buffer: String,
    diff: String,
    oriv: String,
    sampler: String,
    monitor: String,
}

/// `<Prefix>.h`.
#[derive(Template)]
#[template(path = "c/blocks.h", escape = "none")]
pub struct Header {
    c: Common,
    guard: String,
    params: Vec<ParamLine>,
    defines: Vec<Define>,
    errors: Vec<ErrorRow>,
    blocks: Vec<BlockView>,
}

/// `<Prefix>.c`.
#[derive(Template)]
#[template(path = "c/blocks.c", escape = "none")]
pub struct Source {
    c: Common,
    terms: Vec<Term>,
    real_max: String,
    order: String,
    instruments: String,
    window: String,
    tau_len: String,
    diff_order: String,
    lag: String,
    buffer_size: String,
    slice: String,
    ref_models: String,
    psi_name: String,
    confirm: String,
    count_max: String,
    err_none: String,
    err_sample: String,
    err_numeric: String,
    err_no_updates: String,
    err_threshold: String,
    err_reference: String,
    state_disabled: String,
    state_learning: String,
    state_monitoring: String,
}

/// The test driver (reads a scenario on stdin, prints bit patterns).
#[derive(Template)]
#[template(path = "c/driver.c", escape = "none")]
pub struct Driver {
    c: Common,
    order: String,
    real_bits: &'static str,
    outputs: Vec<DumpItem>,
    state: Vec<DumpItem>,
}

/// The timing driver of the benchmark (reads torque samples, times the pipeline).
#[derive(Template)]
#[template(path = "c/bench.c", escape = "none")]
pub struct Bench {
    c: Common,
    real_bits: &'static str,
    every: usize,
    threshold: String,
    count_max_ticks: usize,
}

fn common(plan: &Plan) -> Common {
    let kind = plan.params.real;
    let names = &plan.names;
    let lreal = kind == RealKind::Lreal;
    Common {
        prefix: plan.params.name.clone(),
        upper: plan.params.name.to_uppercase(),
        version: env!("CARGO_PKG_VERSION"),
        real: real_type(kind),
        real_name: kind.st_name(),
        zero: real_literal(0.0, kind),
        one: real_literal(1.0, kind),
        fabs: if lreal { "fabs" } else { "fabsf" },
        sqrt: if lreal { "sqrt" } else { "sqrtf" },
        buffer: names.buffer.clone(),
        diff: names.diff.clone(),
        oriv: names.oriv.clone(),
        sampler: names.sampler.clone(),
        monitor: names.monitor.clone(),
    }
}

fn c_type(plan: &Plan, kind: Kind) -> String {
    match kind {
        Kind::Real => real_type(plan.params.real).to_string(),
        Kind::Dint => "int32_t".into(),
        Kind::Udint => "uint32_t".into(),
        Kind::Bool => "bool".into(),
        Kind::Block(b) => format!("struct {}", block_name(plan, b)),
        Kind::BufferRef => format!("struct {}*", plan.names.buffer),
    }
}

fn block_view(plan: &Plan, block: BlockId, doc: String) -> BlockView {
    let c = Ctx::new(plan);
    let mut sections: Vec<SectionView> = Vec::new();
    for m in members(block) {
        let dims: String = m
            .dims
            .iter()
            .map(|d| format!("[{}]", c.mac(d.macro_suffix())))
            .collect();
        let view = MemberView {
            decl: format!("{} {}{dims};", c_type(plan, m.kind), m.name),
            doc: m.doc,
        };
        match sections.last_mut() {
            Some(s) if s.title == m.section.title() => s.members.push(view),
            _ => sections.push(SectionView {
                title: m.section.title(),
                members: vec![view],
            }),
        }
    }
    BlockView {
        name: block_name(plan, block).to_string(),
        doc,
        sections,
        function: block != BlockId::Buffer,
    }
}

fn header(plan: &Plan) -> Header {
    let c = Ctx::new(plan);
    let p = &plan.params;
    let kind = p.real;
    let def = |name: &str, value: String, doc: &str| Define {
        name: c.mac(name),
        value,
        doc: doc.to_string(),
    };
    let mut defines = vec![
        def("ORDER", plan.n.to_string(), "AR order n"),
        def("INSTRUMENTS", plan.m.to_string(), "instruments m = n + q"),
        def("DIFF_ORDER", plan.d.to_string(), "difference order D"),
        def("TAU_LEN", plan.tau_len.to_string(), "torque history D + 1"),
        def("WINDOW", plan.window.to_string(), "ORIV window D + m + 1"),
        def("LAG", plan.lag.to_string(), "z(t) starts at y(t - LAG)"),
        def("BANKS", "2".into(), "banks of the double buffer"),
        def("BUFFER_SIZE", p.buffer.to_string(), "samples per bank N"),
        def("SLICE", p.slice.to_string(), "samples per monitor call S"),
        def(
            "REF_MODELS",
            p.ref_models.to_string(),
            "models averaged into the reference R",
        ),
        def(
            "CONFIRM",
            p.confirm.to_string(),
            "models above the threshold to latch C",
        ),
        def(
            "PSI",
            real_literal(p.psi, kind),
            "initial covariance P(0) = psi * I",
        ),
        def(
            "THRESHOLD_DEFAULT",
            real_literal(p.threshold, kind),
            "suggested Threshold input",
        ),
        def(
            "REAL_MAX",
            real_literal(
                match kind {
                    RealKind::Lreal => f64::MAX,
                    RealKind::Real => f32::MAX as f64,
                },
                kind,
            ),
            "largest finite value: fabs(x) <= it is the finiteness test (FALSE for NaN)",
        ),
        def(
            "COUNT_MAX",
            "UINT32_MAX".into(),
            "saturation value of the UDINT counters",
        ),
        def("ERR_NONE", ERR_NONE.to_string(), "no error"),
    ];
    for e in ERROR_CODES {
        let short = e.meaning.split(';').next().unwrap_or(e.meaning);
        defines.push(def(e.name, format!("0x{:X}", e.code), short));
    }
    for (name, value, doc) in [
        ("STATE_DISABLED", STATE_DISABLED, "State: not enabled"),
        (
            "STATE_LEARNING",
            STATE_LEARNING,
            "State: learning the reference",
        ),
        (
            "STATE_MONITORING",
            STATE_MONITORING,
            "State: comparing with the reference",
        ),
    ] {
        defines.push(def(name, value.to_string(), doc));
    }
    let params = [
        ("order n", p.order.to_string()),
        ("extra instruments q", p.q.to_string()),
        (
            "difference order D",
            format!(
                "{} (cam polynomial degree {})",
                p.diff_order,
                p.diff_order + 1
            ),
        ),
        ("buffer N", p.buffer.to_string()),
        ("reference models R", p.ref_models.to_string()),
        ("threshold Th", format!("{:?}", p.threshold)),
        ("psi", format!("{:?}", p.psi)),
        ("real", format!("{} ({})", kind.st_name(), real_type(kind))),
        ("slice S", p.slice.to_string()),
        ("confirm C", p.confirm.to_string()),
        ("name", p.name.clone()),
    ]
    .into_iter()
    .map(|(name, value)| ParamLine { name, value })
    .collect();
    let errors = ERROR_CODES
        .iter()
        .map(|e| ErrorRow {
            define: c.mac(e.name),
            code: format!("0x{:X}", e.code),
            meaning: wrap(e.meaning, 80),
        })
        .collect();
    let names = &plan.names;
    let blocks = vec![
        block_view(
            plan,
            BlockId::Buffer,
            "The double buffer: the sampler fills one bank while the monitor reads the other."
                .into(),
        ),
        block_view(
            plan,
            BlockId::Diff,
            format!(
                "The differencer: Y = the difference of order {} of X.",
                plan.d
            ),
        ),
        block_view(
            plan,
            BlockId::Oriv,
            "The overdetermined recursive instrumental-variable estimator.".into(),
        ),
        block_view(
            plan,
            BlockId::Sampler,
            format!(
                "Fast task: copies one sample per call into {}.",
                names.buffer
            ),
        ),
        block_view(
            plan,
            BlockId::Monitor,
            format!(
                "Slow task: identifies one model per full bank, at most {} samples per call.",
                p.slice
            ),
        ),
    ];
    Header {
        c: common(plan),
        guard: format!("{}_H", c.upper),
        params,
        defines,
        errors,
        blocks,
    }
}

fn source(plan: &Plan) -> Source {
    let c = Ctx::new(plan);
    let kind = plan.params.real;
    let terms = plan
        .binomial
        .iter()
        .enumerate()
        .skip(1)
        .map(|(index, &b)| Term {
            op: if b < 0 { "-" } else { "+" },
            factor: if b.abs() == 1 {
                String::new()
            } else {
                format!("{} * ", real_literal(b.abs() as f64, kind))
            },
            index,
        })
        .collect();
    Source {
        c: common(plan),
        terms,
        real_max: c.mac("REAL_MAX"),
        order: c.mac("ORDER"),
        instruments: c.mac("INSTRUMENTS"),
        window: c.mac("WINDOW"),
        tau_len: c.mac("TAU_LEN"),
        diff_order: c.mac("DIFF_ORDER"),
        lag: c.mac("LAG"),
        buffer_size: c.mac("BUFFER_SIZE"),
        slice: c.mac("SLICE"),
        ref_models: c.mac("REF_MODELS"),
        confirm: c.mac("CONFIRM"),
        psi_name: c.mac("PSI"),
        count_max: c.mac("COUNT_MAX"),
        err_none: c.mac("ERR_NONE"),
        err_sample: c.mac("ERR_SAMPLE"),
        err_numeric: c.mac("ERR_NUMERIC"),
        err_no_updates: c.mac("ERR_NO_UPDATES"),
        err_threshold: c.mac("ERR_THRESHOLD"),
        err_reference: c.mac("ERR_REFERENCE"),
        state_disabled: c.mac("STATE_DISABLED"),
        state_learning: c.mac("STATE_LEARNING"),
        state_monitoring: c.mac("STATE_MONITORING"),
    }
}

fn real_bits(kind: RealKind) -> &'static str {
    match kind {
        RealKind::Lreal => "uint64_t",
        RealKind::Real => "uint32_t",
    }
}

/// The test driver's source (`driver.c`).
pub fn driver(plan: &Plan) -> Result<String, askama::Error> {
    let mut all = Vec::new();
    dump_items(plan, BlockId::Monitor, "", "m->", &mut all);
    let outputs = all
        .iter()
        .filter(|d| crate::scenario::is_monitor_output(&d.path))
        .cloned()
        .collect();
    dump_items(plan, BlockId::Sampler, "Sampler.", "s->", &mut all);
    dump_items(plan, BlockId::Buffer, "Buf.", "b->", &mut all);
    Driver {
        c: common(plan),
        order: Ctx::new(plan).mac("ORDER"),
        real_bits: real_bits(plan.params.real),
        outputs,
        state: all,
    }
    .render()
}

/// The benchmark's timing driver (`bench.c`): the monitor every `every` ticks, at most
/// `max_ticks` samples.
pub fn bench_driver(plan: &Plan, every: usize, max_ticks: usize) -> Result<String, askama::Error> {
    Bench {
        c: common(plan),
        real_bits: real_bits(plan.params.real),
        every,
        threshold: Ctx::new(plan).mac("THRESHOLD_DEFAULT"),
        count_max_ticks: max_ticks,
    }
    .render()
}

/// Emits `[("<Prefix>.h", ..), ("<Prefix>.c", ..)]`.
pub fn emit_c(plan: &Plan) -> Result<Vec<(String, String)>, askama::Error> {
    let name = &plan.params.name;
    Ok(vec![
        (format!("{name}.h"), header(plan).render()?),
        (format!("{name}.c"), source(plan).render()?),
    ])
}
