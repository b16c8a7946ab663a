//! What crosses the WebSocket: parameter values as JSON (typed by the effect's spec), and the
//! bulk signals as one binary frame — a JSON header and the `f32` samples after it, so a message
//! and its numbers always arrive together and the page reads them without parsing text.

use std::collections::BTreeMap;

use serde_json::{Value as Json, json};

use adverb_core::Value;
use adverb_core::spec::{EffectSpec, ParamKind, ParamSpec};

use crate::protocol::{EffectInfo, ParamInfo};

/// How many columns a plot of a long signal is sent as. A plot is at most a screen wide, so a
/// signal of more frames than twice this is sent as each column's two extremes (its first
/// and last frame's times), which draw exactly as every frame would: the page draws each
/// pixel column's min and max either way.
pub const PLOT_COLUMNS: usize = 2048;

/// For a signal of `frames` frames, each column's frame range, when it is long enough to be
/// sent per column; `None`: every frame is sent.
pub fn columns(frames: usize) -> Option<Vec<std::ops::Range<usize>>> {
    if frames <= 2 * PLOT_COLUMNS {
        return None;
    }
    Some(
        (0..PLOT_COLUMNS)
            .map(|c| c * frames / PLOT_COLUMNS..(c + 1) * frames / PLOT_COLUMNS)
            .collect(),
    )
}

/// Each column's extremes of `samples`, in the order they occur (two values a column).
pub fn extremes(samples: &[f32], columns: &[std::ops::Range<usize>]) -> Vec<f32> {
    let mut out = Vec::with_capacity(2 * columns.len());
    for range in columns {
        let part = &samples[range.clone()];
        // The values in one pass that vectorises, then which comes first (a shorter scan).
        let (lo, hi) = adverb_motion::extent(part);
        let first = part.iter().position(|&v| v == lo || v == hi);
        out.extend(match first {
            Some(i) if part[i] == hi => [hi, lo],
            _ => [lo, hi],
        });
    }
    out
}

/// Each column's first and last time of `times`: where its two values are drawn.
pub fn column_times(times: &[f32], columns: &[std::ops::Range<usize>]) -> Vec<f32> {
    columns
        .iter()
        .flat_map(|r| [times[r.start], times[r.end - 1]])
        .collect()
}

/// Where frame `frame` of the whole signal is among what is sent: for a long signal, the first
/// value of the [`columns`] range holding it (the last `c` with `c * frames / PLOT_COLUMNS` at
/// or before `frame`).
pub fn sent_index(frame: usize, frames: usize) -> usize {
    if frames > 2 * PLOT_COLUMNS {
        2 * (((frame + 1) * PLOT_COLUMNS - 1) / frames)
    } else {
        frame
    }
}

/// A parameter value as the page shows it: points as `[[x, y], …]`, the rest as JSON has them.
pub fn to_json(kind: &ParamKind, value: &Value) -> Json {
    match (kind, value) {
        (ParamKind::Points { .. }, Value::FloatList(flat)) => {
            Json::Array(flat.chunks(2).map(|p| json!(p)).collect())
        }
        (_, Value::Float(x)) => json!(x),
        (_, Value::Int(x)) => json!(x),
        (_, Value::Bool(x)) => json!(x),
        (_, Value::Text(x)) => json!(x),
        (_, Value::FloatList(x)) => json!(x),
    }
}

/// The page's value for `param`, typed by its spec; the spec's own checks (range, length)
/// come after, when the stage is built.
pub fn from_json(param: &ParamSpec, value: &Json) -> Result<Value, String> {
    let wrong = || format!("{}: expected {}, got {value}", param.id, param.kind.name());
    let number = |v: &Json| v.as_f64().ok_or_else(wrong);
    Ok(match &param.kind {
        ParamKind::Float { .. } => Value::Float(number(value)?),
        ParamKind::Int { .. } => {
            let x = number(value)?;
            if x.fract() != 0.0 {
                return Err(wrong());
            }
            Value::Int(x as i64)
        }
        ParamKind::Bool => Value::Bool(value.as_bool().ok_or_else(wrong)?),
        ParamKind::Enum { .. } | ParamKind::Text => {
            Value::Text(value.as_str().ok_or_else(wrong)?.to_string())
        }
        ParamKind::FloatList { .. } => Value::FloatList(
            value
                .as_array()
                .ok_or_else(wrong)?
                .iter()
                .map(number)
                .collect::<Result<_, _>>()?,
        ),
        ParamKind::Points { .. } => {
            let mut flat = Vec::new();
            for point in value.as_array().ok_or_else(wrong)? {
                match point.as_array().map(Vec::as_slice) {
                    Some([x, y]) => {
                        flat.push(number(x)?);
                        flat.push(number(y)?);
                    }
                    _ => return Err(wrong()),
                }
            }
            Value::FloatList(flat)
        }
    })
}

/// A stage's values from the page, by the spec: unknown names are refused here, so the page
/// never sends a parameter the effect does not have unnoticed.
pub fn values(
    spec: &EffectSpec,
    params: &serde_json::Map<String, Json>,
) -> Result<BTreeMap<String, Value>, String> {
    params
        .iter()
        .map(|(id, v)| {
            let param = spec
                .param(id)
                .ok_or_else(|| format!("`{}` has no parameter `{id}`", spec.id))?;
            Ok((id.clone(), from_json(param, v)?))
        })
        .collect()
}

/// A spec as the page builds its controls from it: each parameter's kind is its type's name
/// (`type`, as the spec writes it) with the type's bounds.
pub fn effect_info(spec: &EffectSpec) -> EffectInfo {
    let params = spec
        .params
        .iter()
        .map(|p| {
            let name = p.kind.name();
            let kind = match &p.kind {
                ParamKind::Float { min, max } => json!({"type": name, "min": min, "max": max}),
                ParamKind::Int { min, max } => json!({"type": name, "min": min, "max": max}),
                ParamKind::Enum { values } => json!({"type": name, "values": values}),
                ParamKind::FloatList {
                    min,
                    max,
                    min_len,
                    max_len,
                } => json!({"type": name, "min": min, "max": max, "min_len": min_len, "max_len": max_len}),
                ParamKind::Points {
                    x,
                    y,
                    min_len,
                    max_len,
                } => json!({"type": name, "x": [x.0, x.1], "y": [y.0, y.1], "min_len": min_len, "max_len": max_len}),
                ParamKind::Bool | ParamKind::Text => json!({"type": name}),
            };
            ParamInfo {
                id: p.id.clone(),
                kind,
                default: to_json(&p.kind, &p.default),
                unit: p.unit.clone(),
                doc: p.doc.clone(),
                range: p.kind.range(),
                fills: p.host_fills.clone(),
                role: p.role.map(|r| r.name().to_string()),
            }
        })
        .collect();
    EffectInfo {
        id: spec.id.clone(),
        name: spec.name.clone(),
        description: spec.description.clone(),
        qualities: spec.qualities.clone(),
        params,
    }
}

/// One WebSocket binary frame: the header's length (u32, little-endian), the header (JSON),
/// padding to a multiple of 4, then the numbers as little-endian `f32`.
pub fn frame(header: &impl serde::Serialize, numbers: &[f32]) -> Vec<u8> {
    let head = serde_json::to_string(header).expect("a header always serialises");
    let pad = (4 - (4 + head.len()) % 4) % 4;
    let mut out = Vec::with_capacity(4 + head.len() + pad + numbers.len() * 4);
    out.extend_from_slice(&(head.len() as u32).to_le_bytes());
    out.extend_from_slice(head.as_bytes());
    out.resize(out.len() + pad, b' ');
    for x in numbers {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod column_tests {
    use super::*;

    #[test]
    fn a_long_signal_is_sent_as_its_extremes_per_column() {
        assert!(columns(2 * PLOT_COLUMNS).is_none());
        let n = 10 * PLOT_COLUMNS;
        let samples: Vec<f32> = (0..n)
            .map(|i| if i == 7 { 100.0 } else { (i % 10) as f32 })
            .collect();
        let cols = columns(n).unwrap();
        assert_eq!(cols.len(), PLOT_COLUMNS);
        assert_eq!(cols.iter().map(|r| r.len()).sum::<usize>(), n);
        let sent = extremes(&samples, &cols);
        // Column 0 holds frames 0..10: min 0 at frame 0, then the spike at frame 7.
        assert_eq!(&sent[..2], &[0.0, 100.0]);
        assert_eq!(&sent[2..4], &[0.0, 9.0]);
        assert_eq!(sent_index(15, n), 2);
        // Every frame's sent index is its column's, for lengths that do and do not divide.
        for frames in [n, n + 1, 3 * PLOT_COLUMNS + 7, 1_000_000] {
            for (k, range) in columns(frames).unwrap().iter().enumerate() {
                for frame in [range.start, range.end - 1] {
                    assert_eq!(
                        sent_index(frame, frames),
                        2 * k,
                        "frame {frame} of {frames}"
                    );
                }
            }
        }
        // The maximum first when it comes first; a repeated extreme counts where it first is.
        let mut falling = samples.clone();
        falling[10..20].copy_from_slice(&[3.0, 100.0, 2.0, -5.0, 1.0, 100.0, -5.0, 0.0, 0.0, 0.0]);
        assert_eq!(&extremes(&falling, &cols)[2..4], &[100.0, -5.0]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use adverb_core::effects::{Effects, LoadOptions};

    #[test]
    fn values_round_trip_through_json_by_their_spec() {
        let (effects, errors) = Effects::load(&LoadOptions::default());
        assert!(errors.is_empty(), "{errors:?}");
        for plugin in effects.plugins() {
            for p in &plugin.spec().params {
                let back = from_json(p, &to_json(&p.kind, &p.default)).unwrap();
                assert_eq!(back, p.default, "{} {}", plugin.spec().id, p.id);
            }
        }
        let waveshape = effects.spec("waveshape").unwrap();
        let table = waveshape.param("table").unwrap();
        assert_eq!(
            from_json(table, &json!([[-1, 0], [1, 0.5]])).unwrap(),
            Value::FloatList(vec![-1.0, 0.0, 1.0, 0.5])
        );
        assert!(from_json(table, &json!([[1, 2, 3]])).is_err());
        let steps = effects.spec("kb-interp").unwrap().param("steps").unwrap();
        assert!(
            from_json(steps, &json!(2.5))
                .unwrap_err()
                .contains("expected int")
        );
    }

    #[test]
    fn a_frame_is_its_header_then_aligned_numbers() {
        let f = frame(&json!({"a": 1}), &[1.5, -2.0]);
        let len = u32::from_le_bytes(f[..4].try_into().unwrap()) as usize;
        assert_eq!(&f[4..4 + len], br#"{"a":1}"#);
        let start = f.len() - 8;
        assert_eq!(start % 4, 0);
        assert_eq!(
            f32::from_le_bytes(f[start..start + 4].try_into().unwrap()),
            1.5
        );
    }
}
