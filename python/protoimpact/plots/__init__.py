"""Figures: sweep figures in the style of the paper's Figs. 8–10, snapshot pictures (Figs. 2–7,
the aggregate map of Fig. 3(h)) and run movies.  matplotlib with the Agg backend (no display)."""
