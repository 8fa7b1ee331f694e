#!/usr/bin/env bash
# Markdown tables of a campaign's last `sweep compare`, for docs/trade.md:
#   scripts/trade-tables.sh DB [OBSERVABLE...]
# One row per variant and rate: for each observable, the relative difference
# from the reference ± its standard error (%) and the verdict (E equivalent,
# D different, U undecided, with the seeds per side that would decide it),
# then the CPU seconds per job and the speed-up. Run `sweep compare --db DB`
# (with the tolerances wanted) first.
#
# With TARGET_SE set (in the first observable's unit), a second table gives,
# per variant and rate, the seed-to-seed standard deviation of the first
# observable, the seeds a campaign would need for that standard error of the
# mean, and what they cost in CPU minutes: many small systems against a few
# large ones.
set -euo pipefail
db=${1:?usage: scripts/trade-tables.sh DB [OBSERVABLE...]}
shift
observables=("${@:-p_0.95}")
sweep=${SWEEP:-target/release/sweep}
# The latest report only: a spec edited and run again is a new revision of
# its campaign, with its own report.
campaign=$("$sweep" query --db "$db" --format csv \
  "SELECT campaign_id FROM compare_reports ORDER BY created_at DESC LIMIT 1" | tail -n +2)
[[ -n "$campaign" ]] || { echo "$db: no compare report yet (run sweep compare --db $db)" >&2; exit 1; }
reference=$("$sweep" query --db "$db" --format csv \
  "SELECT reference FROM compare_reports WHERE campaign_id = $campaign" | tail -n +2)
echo "reference: \`$reference\`"
echo
header="| variant | rate |"
rule="|---|---|"
for o in "${observables[@]}"; do
  header+=" $o: Δ/ref (%) | δ |"
  rule+="---|---|"
done
echo "$header CPU s/job | speed-up |"
echo "$rule---|---|"
"$sweep" query --db "$db" --format csv "
  SELECT c.variant, c.rate, c.cpu_seconds_per_job, c.speedup
  FROM variant_costs c LEFT JOIN variants v ON v.variant = c.variant
    AND v.campaign_id = c.campaign_id
  WHERE c.campaign_id = $campaign
  ORDER BY c.rate, v.position" | tail -n +2 |
while IFS=, read -r variant rate cpu speedup; do
  row="| \`$variant\` | $rate |"
  for o in "${observables[@]}"; do
    cell=$("$sweep" query --db "$db" --format csv "
      SELECT CASE WHEN tolerance_rule LIKE '%points%'
                  THEN printf('%+.2f ± %.2f points', difference, difference_se)
                  ELSE printf('%+.2f ± %.2f', 100.0 * relative_difference,
                              100.0 * difference_se / ABS(reference_mean)) END AS diff,
             tolerance_rule AS rule,
             CASE verdict WHEN 'equivalent' THEN 'E' WHEN 'different' THEN 'D'
                  ELSE 'U' || COALESCE(' (' || seeds_needed || ')', '') END AS verdict
      FROM comparisons WHERE campaign_id = $campaign AND variant = '$variant'
        AND rate = '$rate' AND observable = '$o'" | tail -n +2)
    if [[ -z "$cell" ]]; then
      row+=" reference | |"
    else
      IFS=, read -r diff rule_text verdict <<<"$cell"
      row+=" $diff | $rule_text: **$verdict** |"
    fi
  done
  printf '%s %.1f | %.2f× |\n' "$row" "$cpu" "${speedup:-1}"
done

if [[ -n "${TARGET_SE:-}" ]]; then
  o=${observables[0]}
  echo
  echo "cost of a standard error of $TARGET_SE on $o:"
  echo
  echo "| variant | rate | seeds | $o mean | sd | seeds for SE $TARGET_SE | CPU min |"
  echo "|---|---|---|---|---|---|---|"
  "$sweep" query --db "$db" --format csv "
    SELECT k.variant AS variant, k.rate AS rate,
           COALESCE(c.variant_n, r.reference_n) AS n,
           COALESCE(c.variant_mean, r.reference_mean) AS mean,
           COALESCE(c.variant_sem, r.reference_sem) AS sem,
           k.cpu_seconds_per_job AS cpu
    FROM variant_costs k
    LEFT JOIN comparisons c ON c.campaign_id = k.campaign_id
      AND c.variant = k.variant AND c.rate = k.rate AND c.observable = '$o'
    LEFT JOIN (SELECT DISTINCT campaign_id, rate, reference, reference_n,
                      reference_mean, reference_sem
               FROM comparisons WHERE observable = '$o') r
      ON r.campaign_id = k.campaign_id AND r.rate = k.rate AND r.reference = k.variant
    LEFT JOIN variants v ON v.variant = k.variant AND v.campaign_id = k.campaign_id
    WHERE k.campaign_id = $campaign
    ORDER BY k.rate, v.position" | tail -n +2 |
  awk -F, -v se="$TARGET_SE" '{
      sd = $5 * sqrt($3); seeds = (sd / se) ^ 2; if (seeds < 2) seeds = 2
      seeds = int(seeds + 0.999999)
      printf "| `%s` | %s | %d | %.1f | %.1f | %d | %.1f |\n", $1, $2, $3, $4, sd, seeds, seeds * $6 / 60
    }'
fi
