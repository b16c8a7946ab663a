//! `adverb_plugin::effect!`: reads an effect's spec (TOML) when the plugin compiles and generates
//! a typed struct of its parameters, so a parameter is declared once, in the spec the host
//! loads, and a misspelt one is a compile error instead of a run-time `parameter … is missing`.
//! See the `effect!` documentation in `adverb-plugin` for what is generated.

use std::fmt::Write as _;

use proc_macro::TokenStream;

/// See `adverb_plugin::effect!`.
#[proc_macro]
pub fn effect(input: TokenStream) -> TokenStream {
    match expand(input) {
        Ok(code) => code.parse().expect("the generated code is valid Rust"),
        Err(message) => format!("::core::compile_error!({message:?});")
            .parse()
            .expect("a compile_error! call"),
    }
}

/// `spec: "path/relative/to/Cargo.toml", apply: some::path` (a trailing comma is fine).
fn expand(input: TokenStream) -> Result<String, String> {
    let text = input.to_string();
    let mut spec_path = None;
    let mut apply = None;
    for part in split_top_level(&text) {
        let Some((key, value)) = part.split_once(':') else {
            continue;
        };
        match key.trim() {
            "spec" => {
                let value = value.trim();
                let inner = value
                    .strip_prefix('"')
                    .and_then(|v| v.strip_suffix('"'))
                    .ok_or("`spec:` takes a string: the spec's path from the crate's Cargo.toml")?;
                spec_path = Some(inner.to_string());
            }
            "apply" => apply = Some(value.split_whitespace().collect::<String>()),
            other => {
                return Err(format!(
                    "effect!: unknown key `{other}` (expected `spec` and `apply`)"
                ));
            }
        }
    }
    let spec_path = spec_path.ok_or("effect!: missing `spec: \"…\"`")?;
    let apply = apply.ok_or("effect!: missing `apply: your_function`")?;
    let dir = std::env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?;
    let full = std::path::Path::new(&dir).join(&spec_path);
    let toml_text = std::fs::read_to_string(&full)
        .map_err(|e| format!("effect!: cannot read the spec {}: {e}", full.display()))?;
    let spec: toml::Table = toml_text
        .parse()
        .map_err(|e| format!("effect!: {}: {e}", full.display()))?;
    generate(&spec, &spec_path, &apply).map_err(|e| format!("effect!: {}: {e}", full.display()))
}

/// Splits `a: b, c: d::e` at the commas outside brackets.
fn split_top_level(text: &str) -> Vec<String> {
    let (mut parts, mut current, mut depth) = (Vec::new(), String::new(), 0i32);
    for c in text.chars() {
        match c {
            '(' | '[' | '{' | '<' => depth += 1,
            ')' | ']' | '}' | '>' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    parts.push(current);
    parts.into_iter().filter(|p| !p.trim().is_empty()).collect()
}

/// `kb-interp` -> `KbInterp`, `keep_last` -> `KeepLast`.
fn camel(id: &str) -> String {
    id.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut chars = w.chars();
            let first = chars.next().expect("non-empty").to_ascii_uppercase();
            std::iter::once(first).chain(chars).collect::<String>()
        })
        .collect()
}

/// A parameter id as a Rust field name (`keep-last` -> `keep_last`; keywords raw).
fn field(id: &str) -> String {
    let name: String = id
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    const KEYWORDS: &[&str] = &[
        "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn",
        "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
        "return", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
        "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
        "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
    ];
    if KEYWORDS.contains(&name.as_str()) {
        format!("r#{name}")
    } else if name.starts_with(|c: char| c.is_ascii_digit()) {
        format!("_{name}")
    } else {
        name
    }
}

fn generate(spec: &toml::Table, spec_path: &str, apply: &str) -> Result<String, String> {
    let id = spec
        .get("id")
        .and_then(|v| v.as_str())
        .ok_or("the spec has no `id`")?;
    let name = spec.get("name").and_then(|v| v.as_str()).unwrap_or(id);
    let params = match spec.get("param") {
        None => Vec::new(),
        Some(toml::Value::Array(list)) => list.clone(),
        Some(_) => return Err("`param` must be an array of tables ([[param]])".into()),
    };
    let strukt = format!("{}Params", camel(id));
    let mut fields = String::new();
    let mut reads = String::new();
    let mut enums = String::new();
    for p in &params {
        let p = p.as_table().ok_or("every [[param]] is a table")?;
        let pid = p
            .get("id")
            .and_then(|v| v.as_str())
            .ok_or("a [[param]] without `id`")?;
        let kind = p.get("type").and_then(|v| v.as_str()).unwrap_or("");
        let doc = p.get("doc").and_then(|v| v.as_str()).unwrap_or("");
        let unit = p.get("unit").and_then(|v| v.as_str()).unwrap_or("");
        let doc = if unit.is_empty() {
            doc.to_string()
        } else {
            format!("{doc} ({unit})")
        };
        let f = field(pid);
        let (ty, read) = match kind {
            "float" => ("f64".to_string(), format!("params.float({pid:?})?")),
            "int" => ("i64".to_string(), format!("params.int({pid:?})?")),
            "bool" => ("bool".to_string(), format!("params.bool({pid:?})?")),
            "text" => (
                "::std::string::String".to_string(),
                format!("params.text({pid:?})?"),
            ),
            "float-list" => (
                "::std::vec::Vec<f64>".to_string(),
                format!("params.float_list({pid:?})?"),
            ),
            "points" => {
                let may_be_empty = p.get("min_len").and_then(|v| v.as_integer()).unwrap_or(0) == 0;
                let table = format!(
                    "::adverb_plugin::PiecewiseLinear::from_flat(&params.float_list({pid:?})?)"
                );
                if may_be_empty {
                    (
                        "::core::option::Option<::adverb_plugin::PiecewiseLinear>".to_string(),
                        format!(
                            "{{ let flat = params.float_list({pid:?})?; if flat.is_empty() {{ None }} else {{ Some({table}?) }} }}"
                        ),
                    )
                } else {
                    (
                        "::adverb_plugin::PiecewiseLinear".to_string(),
                        format!("{table}?"),
                    )
                }
            }
            "enum" => {
                let values: Vec<String> = p
                    .get("values")
                    .and_then(|v| v.as_array())
                    .ok_or_else(|| format!("enum `{pid}` has no `values`"))?
                    .iter()
                    .map(|v| {
                        v.as_str()
                            .map(str::to_string)
                            .ok_or("enum values are strings")
                    })
                    .collect::<Result<_, _>>()?;
                let ename = camel(pid);
                let choices = values.join("|");
                let mut variants = String::new();
                let mut arms = String::new();
                let mut names = String::new();
                for v in &values {
                    let variant = camel(v);
                    let variant = if variant.starts_with(|c: char| c.is_ascii_digit())
                        || variant.is_empty()
                    {
                        format!("V{variant}")
                    } else {
                        variant
                    };
                    writeln!(
                        variants,
                        "    #[doc = {:?}]\n    {variant},",
                        format!("`{v}`")
                    )
                    .unwrap();
                    writeln!(
                        arms,
                        "            {v:?} => ::core::result::Result::Ok(Self::{variant}),"
                    )
                    .unwrap();
                    writeln!(names, "            Self::{variant} => {v:?},").unwrap();
                }
                writeln!(
                    enums,
                    "#[doc = {doc:?}]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum {ename} {{
{variants}}}

impl {ename} {{
    /// The value's name in the spec.
    pub fn name(self) -> &'static str {{
        match self {{
{names}        }}
    }}
}}

impl ::core::str::FromStr for {ename} {{
    type Err = ::std::string::String;
    fn from_str(s: &str) -> ::core::result::Result<Self, Self::Err> {{
        match s {{
{arms}            other => ::core::result::Result::Err(::std::format!(\"parameter `{pid}`: `{{other}}` is not one of {choices}\")),
        }}
    }}
}}
"
                )
                .unwrap();
                (
                    ename,
                    format!("params.text({pid:?})?.parse::<{}>()?", camel(pid)),
                )
            }
            other => return Err(format!("parameter `{pid}` has an unknown type `{other}`")),
        };
        writeln!(fields, "    #[doc = {doc:?}]\n    pub {f}: {ty},").unwrap();
        writeln!(reads, "            {f}: {read},").unwrap();
    }
    let struct_doc =
        format!("The parameters of `{id}` ({name}), as its spec `{spec_path}` declares them.");
    Ok(format!(
        "{enums}
#[doc = {struct_doc:?}]
#[derive(Debug, Clone, PartialEq)]
pub struct {strukt} {{
{fields}}}

impl {strukt} {{
    /// Reads the host's parameter list (every parameter present and validated by the host).
    pub fn from_params(params: &::adverb_plugin::Params) -> ::core::result::Result<Self, ::std::string::String> {{
        ::core::result::Result::Ok(Self {{
{reads}        }})
    }}
}}

/// The effect on the host's untyped parameters: what the plugin exports, and what native tests
/// and benchmarks call.
pub fn run(
    params: &::adverb_plugin::Params,
    motion: ::adverb_plugin::Motion,
) -> ::core::result::Result<::adverb_plugin::Motion, ::std::string::String> {{
    {apply}(&{strukt}::from_params(params)?, motion)
}}

::adverb_plugin::export_effect! {{
    apply: run,
    spec: ::core::include_str!(::core::concat!(::core::env!(\"CARGO_MANIFEST_DIR\"), \"/\", {spec_path:?})),
}}
"
    ))
}

#[cfg(test)]
mod tests {
    use super::generate;

    /// The macro matches type names itself (a proc-macro crate cannot depend on the SDK that
    /// re-exports it), so this keeps it to the SDK's one list: every type there has a field
    /// type here, and a name not there is refused.
    #[test]
    fn every_param_type_of_the_sdk_has_a_field_type() {
        for t in adverb_plugin::ParamType::ALL {
            let spec = format!(
                "id = \"x\"\n[[param]]\nid = \"p\"\ntype = \"{}\"\nvalues = [\"a\"]\ndoc = \"\"\n",
                t.name()
            );
            let table: toml::Table = spec.parse().unwrap();
            let code = generate(&table, "spec.toml", "apply");
            assert!(code.is_ok(), "{}: {code:?}", t.name());
        }
        let table: toml::Table = "id = \"x\"\n[[param]]\nid = \"p\"\ntype = \"complex\"\n"
            .parse()
            .unwrap();
        assert!(generate(&table, "spec.toml", "apply").is_err());
    }
}
