"""`pilotwave explore`: the interactive browser app (docs/explore.md).

Layers: ``request`` (the form -> a sweep specification), ``refine`` (coarse-to-fine order),
``jobs`` (background map computation, cancellation, the kernel gate), ``orbit`` (one cell's
trajectory and class evidence), ``stored`` (a sweep store's map), ``export`` (the PNG's
Dataset) hold no Panel code and are tested without a browser; ``figures`` (Bokeh), ``view``
(Panel) and ``server`` draw and serve the page. Panel is imported only by the last three.
"""
