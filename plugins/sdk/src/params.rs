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
            Value::Float(_) => "float",
            Value::Int(_) => "int",
            Value::Bool(_) => "bool",
            Value::Text(_) => "text",
            Value::FloatList(_) => "float-list",
        }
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
