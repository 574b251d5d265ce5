#!/usr/bin/python3
"""Re-judge the studies in a report directory against a known-failures file.

    /usr/bin/python3 validation/rejudge.py DIR [validation/known_failures.txt]

A study's section (DIR/STUDY.md) and summary line (DIR/STUDY.summary) mark
each failed criterion as known or not, with the reason, from the
known-failures file as it was when the study started. A long full-mode run
can finish after that file changed (new figures in a reason). This script
rebuilds each section's criteria table and summary line from the study's own
results (DIR/STUDY.json: every criterion's measured value, bound and pass
flag) and the file as it is now, by the rules of validation/harness.cpp.
Nothing measured changes; run `shearcell validate STUDY --out DIR` (any
study) afterwards to put report.md together again.
"""
import json
import pathlib
import sys


def read_known(path):
    out = {}
    for n, line in enumerate(pathlib.Path(path).read_text().splitlines(), 1):
        t = line.strip()
        if not t or t.startswith("#"):
            continue
        a = line.find(" | ")
        cid = line[:a].strip() if a >= 0 else ""
        if a < 0 or "." not in cid or " " in cid:
            sys.exit(f"{path}:{n}: expected \"study.criterion_id | reason\"")
        out[cid] = line[a + 3:].strip()
    return out


def table(criteria, study, known):
    rows, unknown, known_count = [], 0, 0
    for c in criteria:
        # Results written before criteria had ids cannot be matched.
        k = known.get(f"{study}.{c.get('id', '')}")
        if c["pass"]:
            result = "pass (listed as a known failure)" if k is not None else "pass"
        else:
            result = f"**FAIL** (known: {k})" if k is not None else "**FAIL**"
            unknown += k is None
            known_count += k is not None
        cells = [f"{c['what']} (`{c.get('id', '?')}`)", f"{c['value']:.4g}", c["bound"], result, c["reason"]]
        # as md_cell in harness.cpp: a bare | would end the cell
        rows.append("| " + " | ".join(x.replace("|", "\\|").replace("\n", " ") for x in cells) + " |")
    head = "| criterion | measured | bound | result | why this bound |\n|---|---|---|---|---|\n"
    return head + "\n".join(rows) + "\n", unknown, known_count


def main():
    out = pathlib.Path(sys.argv[1])
    known = read_known(sys.argv[2] if len(sys.argv) > 2 else "validation/known_failures.txt")
    for js in sorted(out.glob("*.json")):
        md, summ = js.with_suffix(".md"), js.with_suffix(".summary")
        if not md.exists() or not summ.exists():
            continue
        res = json.loads(js.read_text())
        if not res.get("criteria"):
            continue
        study = js.stem
        text = md.read_text()
        start = text.find("Criteria:\n\n")
        if start < 0:
            continue
        start += len("Criteria:\n\n")
        end = text.find("\n\n", start)
        new, unknown, known_count = table(res["criteria"], study, known)
        md.write_text(text[:start] + new + text[end + 1:])
        fields = summ.read_text().strip().split("|")
        fields[1] = "**FAIL**" if unknown else f"**FAIL** ({known_count} known)" if known_count else "pass"
        summ.write_text("|".join(fields) + "\n")
        print(f"rejudge: {study}: {fields[1]}")


if __name__ == "__main__":
    main()
