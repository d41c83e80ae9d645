use camgen::st::{Machine, Value, compile};

#[test]
fn camhealth_compiles() {
    let src = include_str!("st_data/camhealth.st");
    let p = match compile(src) {
        Ok(p) => p,
        Err(ds) => panic!("{}", camgen::st::diag::render_all(&ds)),
    };
    let mut m = Machine::new(&p);
    let buf = m.alloc("CamHealth_Buffer").unwrap();
    let mon = m.alloc("CamHealth_Monitor").unwrap();
    for k in 0..100 {
        let s = m.path(buf, &format!("Sample[0,{k}]")).unwrap();
        m.write(s, Value::LReal((k as f64 * 0.1).sin())).unwrap();
    }
    let en = m.path(mon, "Enable").unwrap();
    m.write(en, Value::Bool(true)).unwrap();
    m.call(mon, &[("Buf", buf)]).unwrap();
    let d = m.dump(mon);
    println!("{:?}", &d[..d.len().min(40)]);
}
