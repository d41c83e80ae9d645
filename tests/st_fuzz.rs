//! Robustness: lexer + parser + checker never panic and never hang, on deterministic random input.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use camgen::st::compile;

struct XorShift(u64);
impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const WORDS: &[&str] = &[
    "TYPE",
    "END_TYPE",
    "STRUCT",
    "END_STRUCT",
    "FUNCTION_BLOCK",
    "END_FUNCTION_BLOCK",
    "FUNCTION",
    "END_FUNCTION",
    "PROGRAM",
    "END_PROGRAM",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "VAR_IN_OUT",
    "VAR",
    "VAR_TEMP",
    "END_VAR",
    "CONSTANT",
    "RETAIN",
    "ARRAY",
    "OF",
    "IF",
    "THEN",
    "ELSIF",
    "ELSE",
    "END_IF",
    "CASE",
    "END_CASE",
    "FOR",
    "TO",
    "BY",
    "DO",
    "END_FOR",
    "WHILE",
    "END_WHILE",
    "REPEAT",
    "UNTIL",
    "END_REPEAT",
    "EXIT",
    "RETURN",
    "NOT",
    "AND",
    "OR",
    "XOR",
    "MOD",
    "TRUE",
    "FALSE",
    "LREAL",
    "REAL",
    "DINT",
    "INT",
    "SINT",
    "UDINT",
    "BOOL",
    "WORD",
    "ABS",
    "SQRT",
    "EXPT",
    "MIN",
    "MAX",
    "LIMIT",
    "SEL",
    "DINT_TO_LREAL",
    "LREAL_TO_REAL",
    "x",
    "y",
    "Fb",
    "a",
    "S",
    ":=",
    "=>",
    ":",
    ";",
    ",",
    ".",
    "..",
    "(",
    ")",
    "[",
    "]",
    "+",
    "-",
    "*",
    "/",
    "=",
    "<>",
    "<",
    ">",
    "<=",
    ">=",
    "&",
    "0",
    "1",
    "9999",
    "-1",
    "1.0",
    "2.5E-3",
    "LREAL#1.5",
    "16#FF",
    "REAL#-2.0",
    "(*",
    "*)",
    "//",
    "\n",
    "#",
    "_",
    "Mode#Idle",
    "4294967296",
    "99999999999",
];

const VALID: &str = include_str!("st_data/camhealth.st");

const SMALL: &str = "TYPE E : (A, B); END_TYPE
TYPE S : STRUCT v : ARRAY[0..3] OF REAL := [4(1.0)]; e : E := B; END_STRUCT; END_TYPE
FUNCTION F : DINT VAR_INPUT i : DINT; END_VAR VAR_IN_OUT s : S; END_VAR F := i * 2; END_FUNCTION
FUNCTION_BLOCK G VAR_INPUT x : REAL; END_VAR VAR_OUTPUT y : REAL; END_VAR VAR k : DINT; t : S; END_VAR
CASE k OF 0, 1: y := x; 2..4: y := -x; ELSE y := ABS(x) * t.v[k MOD 4]; END_CASE;
WHILE k < 3 DO k := k + F(i := 1, s := t); END_WHILE;
REPEAT k := k - 1; UNTIL k <= 0 END_REPEAT;
IF t.e = A THEN RETURN; END_IF;
END_FUNCTION_BLOCK
PROGRAM P VAR g : G; r : REAL; END_VAR g(x := REAL#1.5, y => r); END_PROGRAM
";

const ALPHABET: &[u8] = b" \n()[]:;=<>.,+-*/#_0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdexyz";

fn random_bytes(rng: &mut XorShift) -> String {
    let n = rng.below(200);
    let bytes: Vec<u8> = (0..n)
        .map(|_| {
            if rng.below(4) == 0 {
                rng.next() as u8
            } else {
                ALPHABET[rng.below(ALPHABET.len())]
            }
        })
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

fn token_soup(rng: &mut XorShift) -> String {
    let n = 1 + rng.below(80);
    let mut s = String::new();
    for _ in 0..n {
        s.push_str(WORDS[rng.below(WORDS.len())]);
        s.push(' ');
    }
    s
}

fn mutate(rng: &mut XorShift, base: &str) -> String {
    let mut b: Vec<u8> = base.as_bytes().to_vec();
    for _ in 0..1 + rng.below(3) {
        let len = b.len().max(1);
        let i = rng.below(len);
        let n = 1 + rng.below(40);
        let j = (i + n).min(b.len());
        match rng.below(5) {
            0 => {
                b.drain(i.min(b.len())..j);
            }
            1 => {
                let chunk = b[i.min(b.len())..j].to_vec();
                let k = rng.below(b.len() + 1);
                b.splice(k..k, chunk);
            }
            2 => {
                let k = rng.below(len);
                let m = (k + n).min(b.len());
                if j <= k {
                    let (x, y) = (b[i..j].to_vec(), b[k..m].to_vec());
                    b.splice(k..m, x);
                    b.splice(i..j, y);
                }
            }
            3 => {
                let w = WORDS[rng.below(WORDS.len())].as_bytes().to_vec();
                let k = rng.below(b.len() + 1);
                b.splice(k..k, w);
            }
            _ => {
                if !b.is_empty() {
                    let k = rng.below(b.len());
                    let alphabet = b"();:=.0aZ+-[]#";
                    b[k] = alphabet[rng.below(alphabet.len())];
                }
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn pathological() -> Vec<String> {
    let wrap = |body: String| format!("PROGRAM P VAR x : DINT; END_VAR {body} END_PROGRAM");
    vec![
        wrap(format!(
            "x := {}1{};",
            "(".repeat(10_000),
            ")".repeat(10_000)
        )),
        wrap(format!("x := {}1;", "-".repeat(10_000))),
        wrap(format!("x := {}TRUE;", "NOT ".repeat(10_000))),
        wrap(format!("x := 1{};", " + 1".repeat(10_000))),
        wrap(format!("x := x{};", ".a".repeat(10_000))),
        wrap(format!("x := x{};", "[0]".repeat(10_000))),
        wrap(format!(
            "{}x := 1;{}",
            "IF TRUE THEN ".repeat(5_000),
            " END_IF;".repeat(5_000)
        )),
        format!("TYPE T : {}DINT; END_TYPE", "ARRAY[0..1] OF ".repeat(5_000)),
        wrap(format!("x := F({});", "1, ".repeat(5_000))),
        "(* unterminated".to_string(),
        format!(
            "PROGRAM P VAR a : ARRAY[0..{}] OF LREAL; END_VAR END_PROGRAM",
            u64::MAX
        ),
        "PROGRAM P VAR a : ARRAY[0..99999999, 0..99999999] OF LREAL; END_VAR END_PROGRAM".into(),
        "PROGRAM P VAR a : ARRAY[0..3] OF LREAL := [4294967295(1.0)]; END_VAR END_PROGRAM".into(),
    ]
}

#[test]
fn front_end_never_panics_or_hangs() {
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let start = Instant::now();
            let mut rng = XorShift(0x2545F4914F6CDD1D);
            let mut tried = 0usize;
            let mut accepted = 0usize;
            let mut inputs = pathological();
            for _ in 0..20_000 {
                inputs.push(match rng.below(4) {
                    0 => random_bytes(&mut rng),
                    1 => token_soup(&mut rng),
                    2 => mutate(&mut rng, SMALL),
                    _ => mutate(&mut rng, VALID),
                });
            }
            for (n, src) in inputs.iter().enumerate() {
                if std::env::var("FUZZ_TRACE").is_ok() {
                    eprintln!("input {n}");
                }
                let r = std::panic::catch_unwind(|| compile(src).is_ok());
                match r {
                    Ok(ok) => accepted += ok as usize,
                    Err(_) => panic!("front end panicked on input:\n{src}"),
                }
                tried += 1;
            }
            tx.send((tried, accepted, start.elapsed())).unwrap();
        })
        .unwrap();
    let (tried, accepted, took) = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("front end hung (or panicked) on some input");
    worker.join().unwrap();
    println!("fuzz: {tried} inputs tried, {accepted} compiled, in {took:?}");
    assert!(tried >= 20_000);
}
