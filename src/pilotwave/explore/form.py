"""The page's form: one widget per field of ``request.parse_form``, and each field's error
message just below it."""

from __future__ import annotations

import html
from typing import Any, Callable

import panel as pn

from .page_text import CHOICES, FORM_FIELDS, LABELS, text
from .request import DEFAULTS


class Form:
    """The controls column. ``on_change(name)`` is called when a field's value changes."""

    def __init__(self, initial: dict[str, str], on_change: Callable[[str], None]) -> None:
        self.fields: dict[str, Any] = {}
        # a field's error pane is made when it is first needed: 21 empty HTML panes, one per
        # field, tripled the page's load in Chromium (docs/explore.md)
        self.errors: dict[str, pn.pane.HTML] = {}
        self.heading = pn.pane.HTML("<h2 style='margin:0'>pilotwave explore</h2>")
        for name in FORM_FIELDS:
            label = LABELS.get(name, name)
            if name in CHOICES:
                options = list(CHOICES[name])
                w = pn.widgets.Select(name=label, options=options, width=260,
                                      value=initial[name] if initial[name] in options
                                      else DEFAULTS[name], css_classes=[f"pw-field-{name}"])
            else:
                w = pn.widgets.TextInput(name=label, value=initial[name], width=260,
                                         css_classes=[f"pw-field-{name}"])
            w.param.watch(lambda event, name=name: on_change(name), "value")
            self.fields[name] = w
        self.column = pn.Column(self.heading, *self.fields.values(), width=290, scroll=True,
                                height=900)
        self.sync_visibility()

    def values(self) -> dict[str, str]:
        return {k: str(w.value) for k, w in self.fields.items()}

    def sync_visibility(self) -> None:
        """Multimode fields for the multimode model, x0 and X0 for a custom IC, the swept
        quantities disabled."""
        f = self.fields
        for n in ("wave", "modes", "decay"):
            f[n].visible = f["model"].value == "multimode"
        for n in ("x0", "X0"):
            f[n].visible = f["ic"].value == "custom"
        swept = {f["x_axis"].value, f["y_axis"].value}
        for n in ("A", "B", "sigma", "r", "x0", "X0"):
            f[n].disabled = n in swept

    def show_errors(self, errors: dict[str, str]) -> None:
        """Each field's message in a pane just below it (class ``pw-error-<field>``); the
        column changes only when the set of fields with a message does."""
        for name, message in errors.items():
            if name not in self.errors:
                self.errors[name] = pn.pane.HTML("", css_classes=[f"pw-error-{name}"],
                                                 styles={"color": "#b00020"}, margin=(0, 10))
            self.errors[name].object = text(html.escape(message))
        for name in self.errors.keys() - errors.keys():
            self.errors[name].object = ""
        items: list[Any] = [self.heading]
        for name, w in self.fields.items():
            items.append(w)
            if name in self.errors and self.errors[name].object:
                items.append(self.errors[name])
        if [id(o) for o in self.column.objects] != [id(o) for o in items]:
            self.column.objects = items
