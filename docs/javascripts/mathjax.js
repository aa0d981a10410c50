// MathJax for pymdownx.arithmatex (generic mode): \( ... \) inline, \[ ... \] display. Loaded before
// javascripts/mathjax/tex-chtml.js, which the site serves itself (docs/hooks.py), so it works offline.
window.MathJax = {
  tex: { inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true, processEnvironments: true },
  options: { ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex" },
};
