//! Section 1: what was run, with which program and model, where, by whom.

use super::html::{Cell, Html};
use super::{Page, SECTIONS};

pub fn section(h: &mut Html, page: &Page) {
    let (id, title) = SECTIONS[0];
    let c = page.campaign;
    h.section(id, title, |h| {
        let g = &page.generator;
        let build = c.build_id.as_deref().unwrap_or("unknown (registered before build ids were recorded)");
        let revision = if c.revisions > 1 {
            format!("the current of {} revisions (same name, edited spec)", c.revisions)
        } else {
            "the only revision".into()
        };
        let rows = vec![
            vec![Cell::text("campaign"), Cell::text(&c.name)],
            vec![Cell::text("revision"), Cell::text(format!("{revision}; registered {}", c.created_at))],
            vec![Cell::text("spec file"), Cell::text(&c.spec_path)],
            vec![Cell::text("spec hash"), Cell::text(&c.spec_hash)],
            vec![Cell::text("program version (registration)"), Cell::text(&c.program_version)],
            vec![Cell::text("build id (registration)"), Cell::text(build)],
            vec![Cell::text("model version (registration)"), Cell::number(c.model_version.to_string(), c.model_version as f64)],
            vec![
                Cell::text("this report"),
                Cell::text(format!(
                    "sweep {} (build {}), model version {}, on {} at {}",
                    g.program_version, g.build_id, g.model_version, g.host, g.at
                )),
            ],
        ];
        h.table("provenance", "The campaign", &[], rows);
        if i64::from(g.model_version) != c.model_version {
            h.element(
                "p",
                "class=\"banner partial\"",
                &format!(
                    "The campaign was registered with model version {}; this program has model version {}: \
                     its jobs would give other trajectories if run again.",
                    c.model_version, g.model_version
                ),
            );
        }
        invocations(h, page);
        verifications(h, page);
        h.element("h3", "", "The spec as given");
        h.element("pre", "id=\"spec-text\"", &c.spec_text);
        h.element("h3", "", "The spec as resolved (every default filled in)");
        let resolved = serde_json::from_str::<serde_json::Value>(&c.resolved_json)
            .ok()
            .and_then(|v| serde_json::to_string_pretty(&v).ok())
            .unwrap_or_else(|| c.resolved_json.clone());
        h.element("pre", "id=\"spec-resolved\"", &resolved);
    });
}

fn invocations(h: &mut Html, page: &Page) {
    if page.invocations.is_empty() {
        h.not_applicable(
            "No invocation is recorded for this campaign (databases from before migration 4).",
        );
        return;
    }
    let hosts: std::collections::BTreeSet<&str> =
        page.invocations.iter().map(|i| i.host.as_str()).collect();
    h.paragraph(&format!(
        "Hosts: {}. Every invocation that wrote to the database for this campaign:",
        hosts.into_iter().collect::<Vec<_>>().join(", ")
    ));
    let rows = page
        .invocations
        .iter()
        .map(|i| {
            vec![
                Cell::text(&i.at),
                Cell::text(&i.command),
                Cell::text(&i.command_line),
                Cell::text(format!("{} ({})", i.program_version, i.build_id)),
                Cell::text(&i.host),
                Cell::number(i.pool.to_string(), i.pool as f64),
                Cell::number(i.pid.to_string(), i.pid as f64),
            ]
        })
        .collect();
    h.table(
        "invocations",
        "Invocations",
        &[
            "UTC",
            "command",
            "command line",
            "version (build)",
            "host",
            "workers",
            "pid",
        ],
        rows,
    );
}

fn verifications(h: &mut Html, page: &Page) {
    if page.verifications.is_empty() {
        h.not_applicable(
            "No `sweep verify` is recorded for this campaign: its stored states and samples have not been checked.",
        );
        return;
    }
    let rows = page
        .verifications
        .iter()
        .map(|v| {
            vec![
                Cell::text(&v.at),
                Cell::text(if v.campaign_id.is_some() {
                    "this campaign"
                } else {
                    "the whole database"
                }),
                Cell::text(&v.checked),
                Cell::text(&v.verdict),
                Cell::text(format!("{} ({})", v.program_version, v.build_id)),
                Cell::text(&v.host),
            ]
        })
        .collect();
    h.table(
        "verifications",
        "Verifications (sweep verify)",
        &[
            "UTC",
            "scope",
            "checked",
            "verdict",
            "version (build)",
            "host",
        ],
        rows,
    );
}
