"""The benchmark's scorecard in the HTML report (`hyservo benchmark`, docs/benchmark.md): a
results root's benchmark folders, each with its scorecard.json, as tables at the top of the page."""
import os

from hyservo_results import read_json


def benchmark_folders(root):
    """The folders under root holding a scorecard.json, by name."""
    found = []
    for entry in sorted(os.listdir(root)):
        if os.path.isfile(os.path.join(root, entry, "scorecard.json")):
            found.append(entry)
    return found


def cell(value, best, href, why, escape):
    """A number (bold when the column's best), or why there is none: "&ndash;" the step does not
    run the controller, "stopped" its run stopped, "n/a" the step gives no such number."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        text = "%.4g" % value
        text = "<b>%s</b>" % text if best else text
    else:
        text = why
    return "<td><a href='%s'>%s</a></td>" % (escape(href), text)


def card_table(folder, card, escape):
    scores = card["scores"]
    head = "".join("<th title='%s'>%s%s</th>" % (
        escape(s["doc"]), escape(s["name"]), " [%s]" % escape(s["unit"]) if s["unit"] else "")
        for s in scores)
    rows = ""
    for c in card["controllers"]:
        cells = ""
        for s in scores:
            v = card["table"][c][s["name"]]
            column = [card["table"][o][s["name"]] for o in card["controllers"]]
            numbers = [w for w in column if isinstance(w, (int, float)) and w is not None]
            lower = s["better"] == "lower"
            best = numbers and v is not None and v == (min(numbers) if lower else max(numbers))
            why = ("&ndash;" if s["step"] in card.get("not_run", {}).get(c, []) else
                   "stopped" if s["step"] in card.get("stopped", {}).get(c, []) else "n/a")
            cells += cell(v, best, "%s/steps/%s/" % (folder, s["step"]), why, escape)
        rows += "<tr><td>%s</td>%s</tr>" % (escape(c), cells)
    return "<table><tr><th>controller</th>%s</tr>%s</table>" % (head, rows)


def scorecard_section(root, escape):
    """The section's HTML, or "" when root holds no benchmark."""
    out = ""
    for folder in benchmark_folders(root):
        card = read_json(os.path.join(root, folder, "scorecard.json"))
        out += ("<h3>%s (<code>%s/scorecard.md</code>)</h3><p>%s</p>%s"
                "<p class='small'>Bold: the best of the column; &ndash;: the step does not run the "
                "controller; stopped: its run stopped; n/a: the step gives no such number (a gain "
                "margin where the phase never crosses -180&deg;). Each cell links to its step; a "
                "column's title holds its definition.</p>" %
                (escape(card["suite"]), escape(folder), escape(card.get("description", "")),
                 card_table(folder, card, escape)))
    if not out:
        return ""
    return ("<h2 id='scorecard'>Scorecard</h2><p>From <code>hyservo benchmark</code> "
            "(docs/benchmark.md): every controller through every step of the suite alike.</p>" +
            out)
