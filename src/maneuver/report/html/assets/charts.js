/* maneuver report.html: makes the page's charts with uPlot from the JSON in
   #maneuver-chart-data (written by maneuver/report/html/charts.py; docs/reports.md).
   Drag to zoom, double-click to zoom out; charts of one group zoom and move their cursor together. */
(function () {
  "use strict";
  var holder = document.getElementById("maneuver-chart-data");
  if (!holder || typeof uPlot === "undefined") return;
  var specs = JSON.parse(holder.textContent);
  var groups = {};
  var made = [];
  var syncing = false;

  function seriesOpts(s) {
    var o = {label: s.label, stroke: s.color, width: s.width || 1.5, scale: s.scale || "y",
             spanGaps: !!s.spanGaps, points: {show: false}};
    if (s.dash) o.dash = s.dash;
    if (s.kind === "points") {
      o.paths = function () { return null; };
      o.points = {show: true, size: s.size || 7, stroke: s.color, fill: s.fill || s.color, width: 1};
    } else if (s.kind === "step") {
      o.paths = uPlot.paths.stepped({align: 1});
    }
    if (s.fill && s.kind !== "points") o.fill = s.fill;
    return o;
  }

  function text(ctx, label, x, y, px, align) {
    ctx.textAlign = align || "left";
    ctx.fillText(label, x, y);
    ctx.textAlign = "left";
  }

  // spans are drawn under the series, lines and labels over them
  function drawSpans(spec) {
    return function (u) {
      var ctx = u.ctx, b = u.bbox;
      ctx.save();
      ctx.beginPath(); ctx.rect(b.left, b.top, b.width, b.height); ctx.clip();
      (spec.marks || []).forEach(function (m) {
        if (m.kind !== "xspan" && m.kind !== "yspan") return;
        ctx.fillStyle = m.color;
        ctx.globalAlpha = m.alpha || 0.2;
        if (m.kind === "xspan") {
          var x0 = u.valToPos(m.x0, "x", true), x1 = u.valToPos(m.x1, "x", true);
          ctx.fillRect(x0, b.top, Math.max(x1 - x0, 1), b.height);
        } else {
          var y0 = u.valToPos(m.y0, m.scale || "y", true), y1 = u.valToPos(m.y1, m.scale || "y", true);
          ctx.fillRect(b.left, Math.min(y0, y1), b.width, Math.abs(y1 - y0));
        }
      });
      ctx.restore();
    };
  }

  function drawLines(spec) {
    return function (u) {
      var ctx = u.ctx, b = u.bbox, px = uPlot.pxRatio || 1;
      ctx.save();
      ctx.beginPath(); ctx.rect(b.left, b.top, b.width, b.height); ctx.clip();
      ctx.font = (11 * px) + "px system-ui, sans-serif";
      ctx.lineWidth = px;
      (spec.marks || []).forEach(function (m) {
        ctx.fillStyle = m.color; ctx.strokeStyle = m.color;
        if (m.kind === "vline") {
          var x = u.valToPos(m.x, "x", true);
          ctx.setLineDash([4 * px, 3 * px]);
          ctx.beginPath(); ctx.moveTo(x, b.top); ctx.lineTo(x, b.top + b.height); ctx.stroke();
          ctx.setLineDash([]);
          if (m.label) text(ctx, m.label, x + 3 * px, b.top + (12 + 12 * (m.row || 0)) * px, px);
        } else if (m.kind === "hline") {
          var y = u.valToPos(m.y, m.scale || "y", true);
          ctx.setLineDash(m.dash ? [5 * px, 3 * px] : []);
          ctx.beginPath(); ctx.moveTo(b.left, y); ctx.lineTo(b.left + b.width, y); ctx.stroke();
          ctx.setLineDash([]);
          if (m.label) text(ctx, m.label, b.left + b.width - 4 * px, y - 3 * px, px, "right");
        } else if (m.kind === "hseg") {
          var ys = u.valToPos(m.y, m.scale || "y", true);
          ctx.setLineDash(m.dash ? [5 * px, 3 * px] : []);
          ctx.lineWidth = 2 * px;
          ctx.beginPath(); ctx.moveTo(u.valToPos(m.x0, "x", true), ys); ctx.lineTo(u.valToPos(m.x1, "x", true), ys);
          ctx.stroke();
          ctx.setLineDash([]); ctx.lineWidth = px;
        } else if (m.kind === "ring") {
          ctx.lineWidth = 2 * px;
          ctx.beginPath();
          ctx.arc(u.valToPos(m.x, "x", true), u.valToPos(m.y, m.scale || "y", true), 7 * px, 0, 2 * Math.PI);
          ctx.stroke();
          ctx.lineWidth = px;
        } else if (m.kind === "xspan" && m.label) {
          ctx.fillStyle = "#333";
          text(ctx, m.label, u.valToPos(m.x0, "x", true) + 2 * px, b.top + b.height - 4 * px, px);
        } else if (m.kind === "yspan" && m.label) {
          ctx.fillStyle = "#555";
          text(ctx, m.label, b.left + 4 * px, u.valToPos(m.y1, m.scale || "y", true) + 12 * px, px);
        }
      });
      ctx.restore();
    };
  }

  // an auto range that also holds the given values (a tolerance the data stay far inside)
  function including(inc) {
    return function (u, min, max) {
      min = min == null ? inc[0] : Math.min(min, inc[0]);
      max = max == null ? inc[1] : Math.max(max, inc[1]);
      var pad = (max - min) * 0.06 || 1;
      return [min - pad, max + pad];
    };
  }

  function zoomTogether(spec) {
    return function (u, key) {
      if (key !== "x" || !spec.group || syncing) return;
      syncing = true;
      (groups[spec.group] || []).forEach(function (o) {
        if (o !== u) o.setScale("x", {min: u.scales.x.min, max: u.scales.x.max});
      });
      syncing = false;
    };
  }

  function cursorOpts(spec) {
    var c = {drag: {x: true, y: true, uni: 40}};
    if (spec.group) c.sync = {key: spec.group};
    return c;
  }

  function make(spec) {
    var el = document.getElementById(spec.id);
    var axes = [{label: spec.x.label}, {label: spec.y.label, scale: "y"}];
    var scales = {x: {time: false}, y: {}};
    if (spec.y.include) scales.y.range = including(spec.y.include);
    if (spec.y2) {
      axes.push({label: spec.y2.label, scale: "y2", side: 1, grid: {show: false}});
      scales.y2 = {};
    }
    var opts = {
      width: Math.max(el.clientWidth, 300), height: spec.height || 300,
      scales: scales, axes: axes,
      series: [{label: spec.x.label}].concat(spec.series.map(seriesOpts)),
      bands: (spec.bands || []).map(function (b) { return {series: [b[0], b[1]], fill: b[2]}; }),
      cursor: cursorOpts(spec),
      hooks: {drawClear: [drawSpans(spec)], draw: [drawLines(spec)], setScale: [zoomTogether(spec)]}
    };
    var u = new uPlot(opts, spec.data, el);
    if (spec.group) (groups[spec.group] = groups[spec.group] || []).push(u);
    made.push({u: u, el: el, height: opts.height});
  }

  specs.forEach(function (spec) {
    try {
      make(spec);
    } catch (e) {  // the other charts still draw; the error is still raised (the tests look for it)
      setTimeout(function () { throw e; });
    }
  });
  window.addEventListener("resize", function () {
    made.forEach(function (c) { c.u.setSize({width: Math.max(c.el.clientWidth, 300), height: c.height}); });
  });
  document.documentElement.setAttribute("data-charts", String(made.length));
})();
