//! Parameter values as the host hands them to a plugin.

/// One parameter value. The host has already checked it against the effect's spec
/// (type, range, list length), so a plugin only reads it.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A `float` parameter.
    Float(f64),
    /// An `int` parameter.
    Int(i64),
    /// A `bool` parameter.
    Bool(bool),
    /// An `enum` or `text` parameter.
    Text(String),
    /// A `float-list` parameter.
    FloatList(Vec<f64>),
}

impl Value {
    /// The spec's name for this value's type (`float`, `int`, `bool`, `text`, `float-list`).
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Float(_) => ParamType::Float,
            Value::Int(_) => ParamType::Int,
            Value::Bool(_) => ParamType::Bool,
            Value::Text(_) => ParamType::Text,
            Value::FloatList(_) => ParamType::FloatList,
        }
        .name()
    }
}

/// The types a spec's parameter may have (`type = "…"` in a `[[param]]`). Their names are
/// written here only: the host's spec reader, its error messages, the studio's controls and
/// (through a test, since a proc-macro crate cannot depend on this one) the `effect!` macro all
/// take them from this list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamType {
    /// A real number in a range.
    Float,
    /// A whole number in a range.
    Int,
    /// `true` or `false`.
    Bool,
    /// One of a fixed set of names.
    Enum,
    /// Any text.
    Text,
    /// A list of reals.
    FloatList,
    /// A table of (x, y) points.
    Points,
}

impl ParamType {
    /// Every type, in the order the docs list them.
    pub const ALL: [ParamType; 7] = [
        ParamType::Float,
        ParamType::Int,
        ParamType::Bool,
        ParamType::Enum,
        ParamType::Text,
        ParamType::FloatList,
        ParamType::Points,
    ];

    /// The name a spec writes.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Float => "float",
            ParamType::Int => "int",
            ParamType::Bool => "bool",
            ParamType::Enum => "enum",
            ParamType::Text => "text",
            ParamType::FloatList => "float-list",
            ParamType::Points => "points",
        }
    }

    /// The type a spec's name stands for.
    pub fn from_name(name: &str) -> Option<ParamType> {
        ParamType::ALL.into_iter().find(|t| t.name() == name)
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Float(x) => write!(f, "{x}"),
            Value::Int(x) => write!(f, "{x}"),
            Value::Bool(x) => write!(f, "{x}"),
            Value::Text(x) => write!(f, "{x}"),
            Value::FloatList(xs) => {
                let parts: Vec<String> = xs.iter().map(|x| x.to_string()).collect();
                write!(f, "{}", parts.join(","))
            }
        }
    }
}

/// The parameters of one call, in spec order, every one present (defaults filled in by the host).
///
/// The typed getters return an error message naming the parameter, ready to be returned from
/// `apply` with `?`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params(Vec<(String, Value)>);

macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $variant:ident, $ty:ty) => {
        $(#[$doc])*
        pub fn $name(&self, id: &str) -> Result<$ty, String> {
            match self.get(id) {
                Some(Value::$variant(x)) => Ok(x.clone()),
                Some(other) => Err(format!(
                    "parameter `{id}` is a {}, expected a {}",
                    other.type_name(),
                    Value::$variant(Default::default()).type_name()
                )),
                None => Err(format!("parameter `{id}` is missing")),
            }
        }
    };
}

impl Params {
    /// Parameters from `(id, value)` pairs.
    pub fn from_pairs<S: Into<String>>(pairs: impl IntoIterator<Item = (S, Value)>) -> Self {
        Params(pairs.into_iter().map(|(k, v)| (k.into(), v)).collect())
    }

    /// The value of parameter `id`, if present.
    pub fn get(&self, id: &str) -> Option<&Value> {
        self.0.iter().find(|(k, _)| k == id).map(|(_, v)| v)
    }

    /// Sets (or adds) parameter `id`.
    pub fn set(&mut self, id: &str, value: Value) {
        match self.0.iter_mut().find(|(k, _)| k == id) {
            Some(slot) => slot.1 = value,
            None => self.0.push((id.to_string(), value)),
        }
    }

    /// All `(id, value)` pairs in order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Value)> {
        self.0.iter().map(|(k, v)| (k.as_str(), v))
    }

    getter!(
        /// A `float` parameter.
        float, Float, f64
    );
    getter!(
        /// An `int` parameter.
        int, Int, i64
    );
    getter!(
        /// A `bool` parameter.
        bool, Bool, bool
    );
    getter!(
        /// An `enum` or `text` parameter.
        text, Text, String
    );
    getter!(
        /// A `float-list` parameter.
        float_list, FloatList, Vec<f64>
    );
}
