//! Figures of the paper (Figs. 3-6) drawn with plotters (SVG and PNG, shipped font; being filled by issue 4).
