// MathJax for pymdownx.arithmatex (generic mode): \( ... \) inline, \[ ... \] display. Loaded before
// javascripts/mathjax/startup.js, which the site serves itself with the components named here
// (docs/hooks.py), so it works offline; no contextual menu (its speech engine would reach for a CDN).
window.MathJax = {
  loader: { load: ["input/tex", "output/chtml"] },
  tex: { inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true, processEnvironments: true },
  options: { ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex", enableMenu: false },
};
