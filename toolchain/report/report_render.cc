#include "toolchain/report/report_internal.h"

namespace trajcast::report::internal {

// ---------------------------------------------------------------- rendering
constexpr const char* kCss = R"CSS(
body{font-family:system-ui,-apple-system,"DejaVu Sans",sans-serif;max-width:1180px;margin:0 auto;padding:16px 24px;color:#222;line-height:1.4}
h1{font-size:26px;margin-bottom:4px}h2{font-size:20px;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:32px}
nav{font-size:13px;columns:2;background:#f6f6f6;padding:8px 16px;border-radius:4px}
nav a{color:#0060a0;text-decoration:none}
table{border-collapse:collapse;margin:8px 0 16px 0;font-size:13px;display:block;overflow-x:auto}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eef2f6}
tr:nth-child(even) td{background:#fafafa}
td:not(:first-child){font-variant-numeric:tabular-nums}
figure{margin:12px 0 20px 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:13px;color:#444}
pre{background:#f6f6f6;padding:8px;overflow-x:auto;font-size:12px}
.notrun{color:#a05000;font-weight:600}
.meta{color:#666;font-size:13px}
)CSS";

std::string RenderHtml(const std::string& title, const std::vector<Section>& sections) {
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" + HtmlEscape(title) +
                  "</title>\n<style>" + kCss + "</style></head><body>\n<h1>" + HtmlEscape(title) + "</h1>\n" +
                  "<p class=\"meta\">One self-contained file: every figure is embedded. Sections whose inputs were not "
                  "given say &ldquo;not run&rdquo;.</p>\n<nav>";
  for (const auto& s : sections) h += "<div><a href=\"#" + s.id + "\">" + HtmlEscape(s.title) + "</a></div>";
  h += "</nav>\n";
  for (const auto& s : sections) {
    h += "<section id=\"" + s.id + "\"><h2>" + HtmlEscape(s.title) + "</h2>\n";
    for (const auto& b : s.blocks) {
      switch (b.kind) {
        case Block::Kind::kText: h += "<p>" + HtmlEscape(b.text) + "</p>\n"; break;
        case Block::Kind::kNotRun: h += "<p class=\"notrun\">not run: " + HtmlEscape(b.text) + "</p>\n"; break;
        case Block::Kind::kPre: h += "<pre>" + HtmlEscape(b.text) + "</pre>\n"; break;
        case Block::Kind::kFigure:
          h += "<figure><img alt=\"" + HtmlEscape(b.text) + "\" src=\"" + DataUri(ImageMime(b.png), b.png) +
               "\"><figcaption>" + HtmlEscape(b.text) + "</figcaption></figure>\n";
          break;
        case Block::Kind::kTable: {
          h += "<table><thead><tr>";
          for (const auto& c : b.table.head) h += "<th>" + HtmlEscape(c) + "</th>";
          h += "</tr></thead><tbody>\n";
          for (const auto& r : b.table.rows) {
            h += "<tr>";
            for (const auto& c : r) h += "<td>" + HtmlEscape(c) + "</td>";
            h += "</tr>\n";
          }
          h += "</tbody></table>\n";
          break;
        }
      }
    }
    h += "</section>\n";
  }
  h += "</body></html>\n";
  return h;
}

std::string MdCell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string RenderMd(const std::string& title, const std::vector<Section>& sections) {
  std::string m = "# " + title + "\n\nThe HTML file beside this one is the same report with every figure embedded; "
                  "here figures are links to the PNG files.\n\n";
  for (const auto& s : sections) {
    m += "## " + s.title + "\n\n";
    for (const auto& b : s.blocks) {
      switch (b.kind) {
        case Block::Kind::kText: m += b.text + "\n\n"; break;
        case Block::Kind::kNotRun: m += "**not run**: " + b.text + "\n\n"; break;
        case Block::Kind::kPre: m += "```\n" + b.text + (b.text.empty() || b.text.back() != '\n' ? "\n" : "") + "```\n\n"; break;
        case Block::Kind::kFigure: m += "![figure](" + b.md_ref + ")\n\n" + b.text + "\n\n"; break;
        case Block::Kind::kTable: {
          m += "|";
          for (const auto& c : b.table.head) m += " " + MdCell(c) + " |";
          m += "\n|";
          for (size_t i = 0; i < b.table.head.size(); ++i) m += "---|";
          m += "\n";
          for (const auto& r : b.table.rows) {
            m += "|";
            for (size_t i = 0; i < b.table.head.size(); ++i) m += " " + MdCell(i < r.size() ? r[i] : "") + " |";
            m += "\n";
          }
          m += "\n";
          break;
        }
      }
    }
  }
  return m;
}

}  // namespace trajcast::report::internal
