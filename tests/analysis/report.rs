//! `sweep report` (issue 19) through the real binary on a real campaign
//! database (tests/analysis/report-campaign.json: two variants that run, one whose
//! jobs all fail, snapshots): the page's sections against the database, no
//! external address, a partial page while `sweep run` writes, and the page
//! rendered by headless Chromium to a PNG and a PDF.

use std::path::{Path, PathBuf};
use std::process::Command as StdCommand;
use std::sync::OnceLock;

use crate::common::cli::{fails, stderr_lines, succeeds, sweep, sweep_child, wait_for_lines};
use rusqlite::Connection;
use scraper::{ElementRef, Html, Selector};

const SPEC: &str = "tests/analysis/report-campaign.json";

/// The section titles the page must carry, in order.
const TITLES: [&str; 6] = [
    "1. Provenance",
    "2. Progress",
    "3. Analysis",
    "4. Comparisons",
    "5. Figures",
    "6. Notes on missing or degenerate data",
];

struct Campaign {
    _dir: tempfile::TempDir,
    db: PathBuf,
    page: PathBuf,
}

/// The campaign run once (jobs of one variant fail: exit 3), analysed and
/// compared (stored), and its report.
fn campaign() -> &'static Campaign {
    static CAMPAIGN: OnceLock<Campaign> = OnceLock::new();
    CAMPAIGN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("report.sqlite");
        let db_s = db.to_str().unwrap();
        let out = sweep().args(["run", SPEC, "--db", db_s]).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(3),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        succeeds(&["analyze", "--db", db_s, "--bootstrap", "20"]);
        let figures = dir.path().join("figures");
        succeeds(&[
            "compare",
            "--db",
            db_s,
            "--bootstrap",
            "20",
            "--out",
            figures.to_str().unwrap(),
        ]);
        let page = dir.path().join("report.html");
        let (stdout, _) = succeeds(&["report", "--db", db_s, "--out", page.to_str().unwrap()]);
        assert_eq!(stdout.trim(), page.to_str().unwrap());
        Campaign {
            _dir: dir,
            db,
            page,
        }
    })
}

fn parse(path: &Path) -> Html {
    Html::parse_document(&std::fs::read_to_string(path).unwrap())
}

fn select<'a>(root: ElementRef<'a>, css: &str) -> Vec<ElementRef<'a>> {
    root.select(&Selector::parse(css).unwrap()).collect()
}

fn text(e: &ElementRef) -> String {
    e.text().collect::<String>()
}

fn section<'a>(page: &'a Html, id: &str) -> ElementRef<'a> {
    let s = select(page.root_element(), &format!("section#{id}"));
    assert_eq!(s.len(), 1, "section {id}");
    s[0]
}

/// Rows of the table of class `class` in `root`: the cells' texts.
fn rows(root: ElementRef, class: &str) -> Vec<Vec<String>> {
    select(root, &format!("table.{class} tbody tr"))
        .iter()
        .map(|tr| select(*tr, "td").iter().map(text).collect())
        .collect()
}

/// The `data-value` of every cell of column `column` of the tables of class `class`.
fn values(root: ElementRef, class: &str, column: usize) -> Vec<f64> {
    select(root, &format!("table.{class} tbody tr"))
        .iter()
        .filter_map(|tr| {
            select(*tr, "td")
                .get(column)
                .and_then(|td| td.value().attr("data-value"))
        })
        .map(|v| v.parse().unwrap())
        .collect()
}

fn query<T: rusqlite::types::FromSql>(db: &Path, sql: &str) -> Vec<T> {
    let conn = Connection::open(db).unwrap();
    let mut st = conn.prepare(sql).unwrap();
    st.query_map([], |r| r.get(0))
        .unwrap()
        .map(Result::unwrap)
        .collect()
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn every_section_has_its_title_in_order() {
    let page = parse(&campaign().page);
    let titles: Vec<String> = select(page.root_element(), "section > h2")
        .iter()
        .map(text)
        .collect();
    assert_eq!(titles, TITLES);
    let banner = select(page.root_element(), "#status")[0];
    assert!(
        text(&banner)
            .starts_with("Complete: every one of its 24 jobs has ended (16 done, 8 failed)"),
        "{}",
        text(&banner)
    );
}

#[test]
fn provenance_is_the_database_s() {
    let c = campaign();
    let page = parse(&c.page);
    let s = section(&page, "provenance");
    let spec_text: Vec<String> = query(&c.db, "SELECT spec_text FROM campaigns");
    assert_eq!(text(&select(s, "#spec-text")[0]), spec_text[0]);
    let resolved: Vec<String> = query(&c.db, "SELECT resolved_json FROM campaigns");
    let shown: serde_json::Value =
        serde_json::from_str(&text(&select(s, "#spec-resolved")[0])).unwrap();
    assert_eq!(
        shown,
        serde_json::from_str::<serde_json::Value>(&resolved[0]).unwrap()
    );
    let table = rows(s, "provenance");
    let row = |k: &str| {
        table
            .iter()
            .find(|r| r[0] == k)
            .unwrap_or_else(|| panic!("{k}"))[1]
            .clone()
    };
    let version: Vec<String> = query(&c.db, "SELECT program_version FROM campaigns");
    assert_eq!(row("program version (registration)"), version[0]);
    let build: Vec<String> = query(&c.db, "SELECT build_id FROM campaigns");
    assert_eq!(row("build id (registration)"), build[0]);
    let model: Vec<i64> = query(&c.db, "SELECT model_version FROM campaigns");
    assert_eq!(row("model version (registration)"), model[0].to_string());
    assert!(row("this report").contains(&format!("model version {}", sweep::engine::MODEL_VERSION)));
    // Every invocation (run, analyze, compare), with its command line.
    let lines: Vec<String> = query(&c.db, "SELECT command_line FROM invocations ORDER BY id");
    let shown: Vec<String> = rows(s, "invocations")
        .into_iter()
        .map(|r| r[2].clone())
        .collect();
    assert_eq!(shown, lines);
    assert_eq!(lines.len(), 3);
}

#[test]
fn progress_counts_and_failures_are_the_database_s() {
    let c = campaign();
    let page = parse(&c.page);
    let s = section(&page, "progress");
    let table = rows(s, "progress");
    for r in &table[..table.len() - 1] {
        let (variant, rate) = (if r[0] == "(no axes)" { "" } else { &r[0] }, &r[1]);
        let count = |status: &str| -> String {
            let n: Vec<i64> = query(
                &c.db,
                &format!(
                    "SELECT COUNT(*) FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                     WHERE cj.variant = '{variant}' AND cj.rate = '{rate}' AND j.status = '{status}'"
                ),
            );
            n[0].to_string()
        };
        assert_eq!(
            (r[3].clone(), r[6].clone()),
            (count("done"), count("failed")),
            "{r:?}"
        );
    }
    let all = table.last().unwrap();
    assert_eq!(
        (all[2].as_str(), all[3].as_str(), all[6].as_str()),
        ("24", "16", "8")
    );
    let cpu: Vec<f64> = query(&c.db, "SELECT SUM(cpu_seconds) FROM jobs");
    let shown = values(s, "progress", 8);
    let total = *shown.last().unwrap();
    assert!(
        (total - cpu[0]).abs() <= 1e-9 * cpu[0],
        "{total} against {}",
        cpu[0]
    );
    let mut errors: Vec<String> = query(&c.db, "SELECT error FROM jobs WHERE status = 'failed'");
    let mut shown: Vec<String> = rows(s, "failures")
        .into_iter()
        .map(|r| r[5].clone())
        .collect();
    errors.sort();
    shown.sort();
    assert_eq!(shown, errors);
    assert!(shown.iter().all(|e| e.contains("overlap")), "{shown:?}");
}

#[test]
fn the_analysis_tables_are_the_stored_fits() {
    let c = campaign();
    let page = parse(&c.page);
    let s = section(&page, "analysis");
    assert!(text(&select(s, "#convention")[0]).contains("value ± fit [bootstrap]"));
    let sources: Vec<String> = select(s, "p.source").iter().map(text).collect();
    assert_eq!(sources.len(), 2, "{sources:?}");
    assert!(
        sources
            .iter()
            .all(|t| t.contains("as stored in the database")),
        "{sources:?}"
    );
    let db_values = |sql: &str| {
        sorted(
            query::<Option<f64>>(&c.db, sql)
                .into_iter()
                .flatten()
                .collect(),
        )
    };
    assert_eq!(
        sorted(values(s, "relaxation-fits", 2)),
        db_values("SELECT p0_mpa FROM relaxation_fits")
    );
    assert_eq!(
        sorted(values(s, "relaxation-fits", 4)),
        db_values("SELECT tau1_ns FROM relaxation_fits")
    );
    assert_eq!(
        sorted(values(s, "rate-coefficients", 2)),
        db_values("SELECT c_mpa FROM rate_coefficients")
    );
    let beta: Vec<f64> = select(s, "table.rate-law tbody tr:first-child td:nth-child(2)")
        .iter()
        .map(|td| td.value().attr("data-value").unwrap().parse().unwrap())
        .collect();
    // Both variants that ran have a rate law (four rates), so none of this is vacuous.
    assert_eq!(db_values("SELECT beta FROM rate_law").len(), 2);
    assert_eq!(sorted(beta), db_values("SELECT beta FROM rate_law"));
    assert_eq!(select(s, "table.log-law").len(), 2);
    assert_eq!(
        sorted(values(s, "asymptote", 1)),
        db_values("SELECT a FROM asymptote UNION ALL SELECT b FROM asymptote")
    );
    // The variant whose jobs all failed says so.
    assert!(
        text(&s).contains("every one of its 8 jobs failed"),
        "{}",
        text(&s)
    );
}

#[test]
fn comparisons_figures_and_pictures_are_there() {
    let c = campaign();
    let page = parse(&c.page);
    let s = section(&page, "comparisons");
    let mut verdicts: Vec<String> = query(
        &c.db,
        "SELECT variant || ' ' || rate || ' ' || observable || ' ' || verdict FROM comparisons",
    );
    let mut shown: Vec<String> = rows(s, "comparisons")
        .into_iter()
        .map(|r| {
            format!(
                "{} {} {} {}",
                r[0],
                r[1],
                r[2],
                r[9].split(' ').next().unwrap()
            )
        })
        .collect();
    verdicts.sort();
    shown.sort();
    assert_eq!(shown, verdicts);
    assert!(!verdicts.is_empty());
    assert_eq!(select(s, "figure#pareto svg").len(), 1);
    let f = section(&page, "figures");
    for name in [
        "fig1_pressure_time",
        "fig2_densification",
        "fig3_delta_p",
        "fig4_dynamic_vs_rate",
        "fig5_relaxation",
        "fig6_coordination",
    ] {
        assert_eq!(select(f, &format!("figure#{name} svg")).len(), 1, "{name}");
    }
    // One picture per rate of the reference variant, each its job's last snapshot.
    assert_eq!(select(f, ".pictures figure svg").len(), 4);
    let notes = section(&page, "notes");
    let stored: Vec<String> = query(&c.db, "SELECT report_json FROM analysis_reports");
    let listed: Vec<String> = select(notes, "li").iter().map(text).collect();
    for report in stored {
        let report: serde_json::Value = serde_json::from_str(&report).unwrap();
        for n in report["notes"].as_array().unwrap() {
            let n = n.as_str().unwrap();
            assert!(
                listed.iter().any(|l| l.ends_with(n)),
                "note {n:?} missing from {listed:?}"
            );
        }
    }
    assert!(
        listed.iter().any(|l| l.contains("not analysed")),
        "{listed:?}"
    );
}

#[test]
fn the_page_names_no_external_address() {
    let html = std::fs::read_to_string(&campaign().page).unwrap();
    let page = Html::parse_document(&html);
    for e in select(page.root_element(), "*") {
        for (name, value) in e.value().attrs() {
            if ["src", "href", "xlink:href", "action", "data", "poster"].contains(&name) {
                assert!(
                    value.starts_with('#'),
                    "<{} {name}={value:?}>",
                    e.value().name()
                );
            }
        }
    }
    assert!(select(
        page.root_element(),
        "script, link, iframe, object, embed, img"
    )
    .is_empty());
    let lower = html.to_lowercase();
    for bad in ["http://", "https://", "@import", "url(", "//cdn"] {
        assert!(!lower.contains(bad), "the page contains {bad:?}");
    }
}

#[test]
fn a_report_while_the_campaign_runs_says_it_is_partial() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("running.sqlite");
    let db_s = db.to_str().unwrap();
    let mut child = sweep_child(&[
        "run",
        SPEC,
        "--db",
        db_s,
        "--jobs",
        "1",
        "--checkpoint-every",
        "0.05",
    ]);
    let mut stderr = stderr_lines(&mut child);
    wait_for_lines(&mut stderr, "checkpoint ", 1);
    let out = dir.path().join("partial.html");
    succeeds(&["report", "--db", db_s, "--out", out.to_str().unwrap()]);
    let status = StdCommand::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    for _ in stderr.by_ref() {}
    child.wait().unwrap();
    let page = parse(&out);
    let banner = select(page.root_element(), "#status.partial");
    assert_eq!(banner.len(), 1, "no partial banner");
    let t = text(&banner[0]);
    assert!(t.starts_with("PARTIAL REPORT: "), "{t}");
    assert!(t.contains("is writing to the database now"), "{t}");
    let titles: Vec<String> = select(page.root_element(), "section > h2")
        .iter()
        .map(text)
        .collect();
    assert_eq!(titles, TITLES);
    // Sections without data say why in one line, never empty.
    for s in select(page.root_element(), "section") {
        assert!(
            !select(s, "p, table, figure, ul").is_empty(),
            "empty section {}",
            text(&s)
        );
    }
    // The database was only read: the report recorded nothing.
    let n: Vec<i64> = query(
        &db,
        "SELECT COUNT(*) FROM invocations WHERE command <> 'run'",
    );
    assert_eq!(n[0], 0);
}

#[test]
fn a_database_without_the_campaign_is_an_error_naming_the_campaigns() {
    let c = campaign();
    let err = fails(&[
        "report",
        "--db",
        c.db.to_str().unwrap(),
        "--campaign",
        "nope",
    ]);
    assert!(
        err.contains("no campaign named \"nope\" (campaigns: report-test)"),
        "{err}"
    );
}

/// Chromium's binary, or a failure that says how to install it.
fn chromium() -> &'static str {
    for name in ["chromium", "chromium-browser"] {
        if StdCommand::new(name)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
        {
            return name;
        }
    }
    panic!(
        "headless Chromium is needed to render the report: install Debian's package \
         (`apt-get install chromium poppler-utils`; .ci/run does it in CI)"
    );
}

#[test]
fn chromium_renders_a_screenshot_that_is_not_blank_and_a_pdf_with_every_title() {
    let browser = chromium();
    let page = &campaign().page;
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("report.png");
    let pdf = dir.path().join("report.pdf");
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let headless = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--hide-scrollbars",
    ];
    let profile = format!("--user-data-dir={}", dir.path().join("profile").display());
    let out = StdCommand::new(browser)
        .args(headless)
        .arg(&profile)
        .args([
            format!("--screenshot={}", png.display()),
            "--window-size=1280,2400".into(),
            url.clone(),
        ])
        .output()
        .unwrap();
    assert!(
        png.exists(),
        "no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).unwrap().to_rgb8();
    let colours: std::collections::HashSet<[u8; 3]> = image.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() > 50,
        "the screenshot has {} colours: blank?",
        colours.len()
    );
    let out = StdCommand::new(browser)
        .args(headless)
        .arg(&profile)
        .args([
            format!("--print-to-pdf={}", pdf.display()),
            "--no-pdf-header-footer".into(),
            url,
        ])
        .output()
        .unwrap();
    assert!(
        pdf.exists(),
        "no PDF: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = StdCommand::new("pdftotext")
        .args([pdf.to_str().unwrap(), "-"])
        .output()
        .expect("pdftotext is needed (Debian's poppler-utils; .ci/run installs it)");
    let text = String::from_utf8_lossy(&text.stdout);
    for title in TITLES {
        assert!(text.contains(title), "the PDF lacks {title:?}");
    }
}

/// The ensemble observables of `sweep compare` (eq. 4's p₀ … τ₂ per rate;
/// eq. 9's β, α, k_v and the asymptote's a, b over all rates, as rate
/// "all") are each variant's own fits: the stored comparison's two means
/// are the values of the two variants' stored analyses (the same options
/// and bootstrap seed), and the difference's SE is √(SE_r² + SE_v²) of
/// their bootstrap errors.
#[test]
fn ensemble_observables_are_compared_from_each_variants_fits() {
    let c = campaign();
    let report = |variant: &str| -> serde_json::Value {
        let conn = Connection::open(&c.db).unwrap();
        let json: String = conn
            .query_row(
                "SELECT report_json FROM analysis_reports WHERE variant = ?1",
                [variant],
                |r| r.get(0),
            )
            .unwrap();
        serde_json::from_str(&json).unwrap()
    };
    let (base, skin) = (report("base"), report("skin_d=0.1"));
    // (value, SE) of an observable in one analysis: the bootstrap's SE.
    let value = |r: &serde_json::Value, rate: &str, o: &str| -> (f64, f64) {
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        match o {
            "p0_mpa" => {
                let fit = r["relaxation_fits"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|x| x["rate"] == rate)
                    .unwrap();
                (f(&fit["fit"]["p0"]), f(&fit["bootstrap_err"][0]))
            }
            "beta" => (
                f(&r["rate_law"]["stage1"]["beta"]),
                f(&r["rate_law"]["beta_bootstrap_err"]),
            ),
            "k_v" => (
                f(&r["rate_law"]["k_v"]),
                f(&r["rate_law"]["k_v_bootstrap_err"]),
            ),
            "asymptote_a" => (f(&r["asymptote"]["a"]), f(&r["asymptote_bootstrap_err"][0])),
            "asymptote_b" => (f(&r["asymptote"]["b"]), f(&r["asymptote_bootstrap_err"][1])),
            _ => unreachable!("{o}"),
        }
    };
    let conn = Connection::open(&c.db).unwrap();
    let rows: Vec<(String, String, f64, f64, f64, f64, f64)> = conn
        .prepare(
            "SELECT rate, observable, reference_mean, reference_sem, variant_mean, variant_sem, difference_se
             FROM comparisons WHERE variant = 'skin_d=0.1'
             AND observable IN ('p0_mpa', 'beta', 'k_v', 'asymptote_a', 'asymptote_b')",
        )
        .unwrap()
        .query_map([], |r| {
            Ok((
                r.get(0)?,
                r.get(1)?,
                r.get(2)?,
                r.get(3)?,
                r.get(4)?,
                r.get(5)?,
                r.get(6)?,
            ))
        })
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let mut seen: Vec<String> = rows.iter().map(|r| format!("{} {}", r.0, r.1)).collect();
    seen.sort();
    let mut expected: Vec<String> = ["s1", "s2", "s3", "s4"]
        .iter()
        .map(|r| format!("{r} p0_mpa"))
        .chain(
            ["asymptote_a", "asymptote_b", "beta", "k_v"]
                .iter()
                .map(|o| format!("all {o}")),
        )
        .collect();
    expected.sort();
    assert_eq!(seen, expected);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    for (rate, o, rm, rs, vm, vs, se) in rows {
        let (bm, bs) = value(&base, &rate, &o);
        let (sm, ss) = value(&skin, &rate, &o);
        assert!(
            close(rm, bm) && close(rs, bs),
            "{rate} {o}: reference {rm} ± {rs}, analysis {bm} ± {bs}"
        );
        assert!(
            close(vm, sm) && close(vs, ss),
            "{rate} {o}: variant {vm} ± {vs}, analysis {sm} ± {ss}"
        );
        assert!(close(se, (rs * rs + vs * vs).sqrt()), "{rate} {o}: SE {se}");
    }
    // The table of `sweep compare` names the fits over all rates (on a copy
    // of the database: the shared one's invocations are another test's).
    let copy = c.page.parent().unwrap().join("ensemble-copy.sqlite");
    conn.execute("VACUUM INTO ?1", [copy.to_str().unwrap()])
        .unwrap();
    let (text, _) = succeeds(&[
        "compare",
        "--db",
        copy.to_str().unwrap(),
        "--bootstrap",
        "20",
        "--out",
        c.page
            .parent()
            .unwrap()
            .join("ensemble-figures")
            .to_str()
            .unwrap(),
    ]);
    assert!(
        text.contains("over all rates (the rate law, eq. 9, and the asymptote)"),
        "{text}"
    );
}
