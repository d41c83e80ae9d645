//! Lexer: source text -> tokens with byte spans.
//!
//! Keywords are case-insensitive. Comments are `(* ... *)` (not nested) and `// ...` to the end of
//! the line. Literals: integers `123`, `1_000`, based `16#FF`, `2#1010`, `8#17`; reals `1.0`,
//! `1.0E-3`, `2.5e+10` (a decimal point is required); typed literals `LREAL#1.5`, `REAL#-2.0`,
//! `DINT#16#FF`, `Color#Red`.

use super::diag::{Diagnostic, Span};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kw {
    Type,
    EndType,
    Struct,
    EndStruct,
    FunctionBlock,
    EndFunctionBlock,
    Function,
    EndFunction,
    Program,
    EndProgram,
    VarInput,
    VarOutput,
    VarInOut,
    Var,
    VarTemp,
    VarGlobal,
    VarExternal,
    EndVar,
    Constant,
    Retain,
    NonRetain,
    Array,
    Of,
    If,
    Then,
    Elsif,
    Else,
    EndIf,
    Case,
    EndCase,
    For,
    To,
    By,
    Do,
    EndFor,
    While,
    EndWhile,
    Repeat,
    Until,
    EndRepeat,
    Exit,
    Return,
    Not,
    And,
    Or,
    Xor,
    Mod,
    True,
    False,
}

const KEYWORDS: &[(&str, Kw)] = &[
    ("TYPE", Kw::Type),
    ("END_TYPE", Kw::EndType),
    ("STRUCT", Kw::Struct),
    ("END_STRUCT", Kw::EndStruct),
    ("FUNCTION_BLOCK", Kw::FunctionBlock),
    ("END_FUNCTION_BLOCK", Kw::EndFunctionBlock),
    ("FUNCTION", Kw::Function),
    ("END_FUNCTION", Kw::EndFunction),
    ("PROGRAM", Kw::Program),
    ("END_PROGRAM", Kw::EndProgram),
    ("VAR_INPUT", Kw::VarInput),
    ("VAR_OUTPUT", Kw::VarOutput),
    ("VAR_IN_OUT", Kw::VarInOut),
    ("VAR", Kw::Var),
    ("VAR_TEMP", Kw::VarTemp),
    ("VAR_GLOBAL", Kw::VarGlobal),
    ("VAR_EXTERNAL", Kw::VarExternal),
    ("END_VAR", Kw::EndVar),
    ("CONSTANT", Kw::Constant),
    ("RETAIN", Kw::Retain),
    ("NON_RETAIN", Kw::NonRetain),
    ("ARRAY", Kw::Array),
    ("OF", Kw::Of),
    ("IF", Kw::If),
    ("THEN", Kw::Then),
    ("ELSIF", Kw::Elsif),
    ("ELSE", Kw::Else),
    ("END_IF", Kw::EndIf),
    ("CASE", Kw::Case),
    ("END_CASE", Kw::EndCase),
    ("FOR", Kw::For),
    ("TO", Kw::To),
    ("BY", Kw::By),
    ("DO", Kw::Do),
    ("END_FOR", Kw::EndFor),
    ("WHILE", Kw::While),
    ("END_WHILE", Kw::EndWhile),
    ("REPEAT", Kw::Repeat),
    ("UNTIL", Kw::Until),
    ("END_REPEAT", Kw::EndRepeat),
    ("EXIT", Kw::Exit),
    ("RETURN", Kw::Return),
    ("NOT", Kw::Not),
    ("AND", Kw::And),
    ("OR", Kw::Or),
    ("XOR", Kw::Xor),
    ("MOD", Kw::Mod),
    ("TRUE", Kw::True),
    ("FALSE", Kw::False),
];

/// The keyword spelled `word` (any case), if it is one.
pub fn keyword(word: &str) -> Option<Kw> {
    KEYWORDS
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case(word))
        .map(|&(_, kw)| kw)
}

/// The spelling of a keyword, for messages.
pub fn keyword_text(kw: Kw) -> &'static str {
    KEYWORDS
        .iter()
        .find(|(_, k)| *k == kw)
        .map_or("?", |(s, _)| s)
}

/// The value part of a literal.
#[derive(Clone, Debug, PartialEq)]
pub enum Lit {
    /// An integer literal (magnitude; a sign is a separate token except after `TYPE#`).
    Int(u128),
    /// A real literal, kept as text (without underscores) so that REAL parses straight to f32.
    Real(String),
    /// `TYPE#Name` with a name (an enumeration value).
    Name(String),
}

#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    Ident(String),
    Kw(Kw),
    Int(u128),
    Real(String),
    /// `TYPE#[-]value`.
    Typed {
        ty: String,
        neg: bool,
        lit: Lit,
    },
    Assign,   // :=
    Arrow,    // =>
    Colon,    // :
    Semi,     // ;
    Comma,    // ,
    Dot,      // .
    DotDot,   // ..
    LParen,   // (
    RParen,   // )
    LBracket, // [
    RBracket, // ]
    Plus,
    Minus,
    Star,
    Slash,
    Eq,
    Ne,
    Lt,
    Gt,
    Le,
    Ge,
    Amp,
    Eof,
}

impl Tok {
    /// How the token is described in "expected X, found Y" messages.
    pub fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("identifier `{s}`"),
            Tok::Kw(k) => format!("keyword `{}`", keyword_text(*k)),
            Tok::Int(v) => format!("integer literal `{v}`"),
            Tok::Real(s) => format!("real literal `{s}`"),
            Tok::Typed { ty, .. } => format!("typed literal `{ty}#...`"),
            Tok::Eof => "end of input".to_string(),
            other => format!("`{}`", punct_text(other)),
        }
    }
}

pub fn punct_text(t: &Tok) -> &'static str {
    match t {
        Tok::Assign => ":=",
        Tok::Arrow => "=>",
        Tok::Colon => ":",
        Tok::Semi => ";",
        Tok::Comma => ",",
        Tok::Dot => ".",
        Tok::DotDot => "..",
        Tok::LParen => "(",
        Tok::RParen => ")",
        Tok::LBracket => "[",
        Tok::RBracket => "]",
        Tok::Plus => "+",
        Tok::Minus => "-",
        Tok::Star => "*",
        Tok::Slash => "/",
        Tok::Eq => "=",
        Tok::Ne => "<>",
        Tok::Lt => "<",
        Tok::Gt => ">",
        Tok::Le => "<=",
        Tok::Ge => ">=",
        Tok::Amp => "&",
        _ => "?",
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub tok: Tok,
    pub span: Span,
}

struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
}

fn lex_err(msg: impl Into<String>, start: usize, end: usize) -> Diagnostic {
    Diagnostic::new("E001", msg, Span::new(start, end))
}

/// Tokenise the whole source. The last token is always `Tok::Eof`.
pub fn lex(src: &str) -> Result<Vec<Token>, Diagnostic> {
    let mut lx = Lexer {
        src: src.as_bytes(),
        pos: 0,
    };
    let mut out = Vec::new();
    loop {
        lx.skip_trivia()?;
        let start = lx.pos;
        if start >= lx.src.len() {
            out.push(Token {
                tok: Tok::Eof,
                span: Span::new(start, start),
            });
            return Ok(out);
        }
        let tok = lx.token()?;
        out.push(Token {
            tok,
            span: Span::new(start, lx.pos),
        });
    }
}

impl Lexer<'_> {
    fn peek(&self, k: usize) -> u8 {
        self.src.get(self.pos + k).copied().unwrap_or(0)
    }

    fn skip_trivia(&mut self) -> Result<(), Diagnostic> {
        loop {
            let c = self.peek(0);
            if c == b' ' || c == b'\t' || c == b'\r' || c == b'\n' {
                self.pos += 1;
            } else if c == b'(' && self.peek(1) == b'*' {
                let start = self.pos;
                self.pos += 2;
                loop {
                    if self.pos >= self.src.len() {
                        return Err(lex_err("unterminated comment", start, start + 2));
                    }
                    if self.peek(0) == b'*' && self.peek(1) == b')' {
                        self.pos += 2;
                        break;
                    }
                    self.pos += 1;
                }
            } else if c == b'/' && self.peek(1) == b'/' {
                while self.pos < self.src.len() && self.peek(0) != b'\n' {
                    self.pos += 1;
                }
            } else {
                return Ok(());
            }
        }
    }

    fn ident(&mut self) -> String {
        let start = self.pos;
        while self.peek(0).is_ascii_alphanumeric() || self.peek(0) == b'_' {
            self.pos += 1;
        }
        String::from_utf8_lossy(&self.src[start..self.pos]).into_owned()
    }

    /// Digits of the given radix with single underscores between them; returns the text without `_`.
    fn digits(&mut self, radix: u32) -> Result<String, Diagnostic> {
        let start = self.pos;
        let mut s = String::new();
        loop {
            let c = self.peek(0);
            if (c as char).is_digit(radix) {
                s.push(c as char);
                self.pos += 1;
            } else if c == b'_' && !s.is_empty() && (self.peek(1) as char).is_digit(radix) {
                self.pos += 1;
            } else {
                break;
            }
        }
        if s.is_empty() {
            return Err(lex_err(
                format!("expected digits of base {radix}"),
                start,
                start + 1,
            ));
        }
        Ok(s)
    }

    fn int_value(&self, digits: &str, radix: u32, start: usize) -> Result<u128, Diagnostic> {
        u128::from_str_radix(digits, radix)
            .ok()
            .filter(|&v| v <= u64::MAX as u128)
            .ok_or_else(|| lex_err("integer literal is too large", start, self.pos))
    }

    /// A number: integer, based integer (`16#FF`) or real. `allow_based` is false after `TYPE#16#`.
    fn number(&mut self, allow_based: bool) -> Result<Lit, Diagnostic> {
        let start = self.pos;
        let int = self.digits(10)?;
        if allow_based && self.peek(0) == b'#' {
            let radix = match int.as_str() {
                "2" => 2,
                "8" => 8,
                "16" => 16,
                _ => return Err(lex_err("base must be 2, 8 or 16", start, self.pos)),
            };
            self.pos += 1;
            let ds = self.digits(radix)?;
            return Ok(Lit::Int(self.int_value(&ds, radix, start)?));
        }
        if self.peek(0) == b'.' && self.peek(1).is_ascii_digit() {
            self.pos += 1;
            let frac = self.digits(10)?;
            let mut text = format!("{int}.{frac}");
            if matches!(self.peek(0), b'e' | b'E') {
                let save = self.pos;
                self.pos += 1;
                let mut sign = "";
                if matches!(self.peek(0), b'+' | b'-') {
                    sign = if self.peek(0) == b'-' { "-" } else { "+" };
                    self.pos += 1;
                }
                if !self.peek(0).is_ascii_digit() {
                    self.pos = save;
                    return Err(lex_err("malformed exponent", start, save + 1));
                }
                let exp = self.digits(10)?;
                text = format!("{text}E{sign}{exp}");
            }
            return Ok(Lit::Real(text));
        }
        Ok(Lit::Int(self.int_value(&int, 10, start)?))
    }

    fn token(&mut self) -> Result<Tok, Diagnostic> {
        let start = self.pos;
        let c = self.peek(0);
        if c.is_ascii_alphabetic() || c == b'_' {
            let word = self.ident();
            if self.peek(0) == b'#' {
                self.pos += 1;
                let mut neg = false;
                if matches!(self.peek(0), b'+' | b'-') {
                    neg = self.peek(0) == b'-';
                    self.pos += 1;
                }
                let c = self.peek(0);
                let lit = if c.is_ascii_digit() {
                    self.number(true)?
                } else if (c.is_ascii_alphabetic() || c == b'_') && !neg {
                    Lit::Name(self.ident())
                } else {
                    return Err(lex_err(
                        "expected a value after `#` in a typed literal",
                        start,
                        self.pos + 1,
                    ));
                };
                return Ok(Tok::Typed { ty: word, neg, lit });
            }
            return Ok(match keyword(&word) {
                Some(kw) => Tok::Kw(kw),
                None => Tok::Ident(word),
            });
        }
        if c.is_ascii_digit() {
            return Ok(match self.number(true)? {
                Lit::Int(v) => Tok::Int(v),
                Lit::Real(s) => Tok::Real(s),
                Lit::Name(_) => unreachable_name(),
            });
        }
        let two = [c, self.peek(1)];
        let (tok, len) = match &two {
            b":=" => (Tok::Assign, 2),
            b"=>" => (Tok::Arrow, 2),
            b".." => (Tok::DotDot, 2),
            b"<>" => (Tok::Ne, 2),
            b"<=" => (Tok::Le, 2),
            b">=" => (Tok::Ge, 2),
            _ => match c {
                b':' => (Tok::Colon, 1),
                b';' => (Tok::Semi, 1),
                b',' => (Tok::Comma, 1),
                b'.' => (Tok::Dot, 1),
                b'(' => (Tok::LParen, 1),
                b')' => (Tok::RParen, 1),
                b'[' => (Tok::LBracket, 1),
                b']' => (Tok::RBracket, 1),
                b'+' => (Tok::Plus, 1),
                b'-' => (Tok::Minus, 1),
                b'*' => (Tok::Star, 1),
                b'/' => (Tok::Slash, 1),
                b'=' => (Tok::Eq, 1),
                b'<' => (Tok::Lt, 1),
                b'>' => (Tok::Gt, 1),
                b'&' => (Tok::Amp, 1),
                _ => {
                    // Report the whole (possibly multi-byte) character.
                    let mut end = start + 1;
                    while end < self.src.len() && (self.src[end] & 0xC0) == 0x80 {
                        end += 1;
                    }
                    let ch = String::from_utf8_lossy(&self.src[start..end]).into_owned();
                    return Err(lex_err(format!("unexpected character `{ch}`"), start, end));
                }
            },
        };
        self.pos += len;
        Ok(tok)
    }
}

/// `number()` never yields a name; kept out of line so the lexer has no panicking path.
fn unreachable_name() -> Tok {
    Tok::Eof
}
