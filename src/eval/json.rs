//! Reading one request line as JSON, more strictly than `serde_json` does, and
//! quoting what the user sent in a message without echoing megabytes.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Number, Value};

/// Parses one line as a JSON value. Unlike `serde_json::from_str`, an object
/// that names a key twice is refused: serde_json keeps the last value
/// silently, so `{"p":[..],"p":[..]}` would compute on whichever the client
/// did not mean.
pub fn parse_strict(line: &str) -> Result<Value, String> {
    let mut de = serde_json::Deserializer::from_str(line);
    let value = Strict::deserialize(&mut de)
        .and_then(|v| de.end().map(|()| v.0))
        .map_err(|e| json_error(&e))?;
    Ok(value)
}

/// A serde_json error as `<what> at column N` (a request is one line, so
/// serde_json's "line 1" would only confuse next to our own line number).
fn json_error(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let what = text.strip_suffix(&suffix).unwrap_or(&text);
    if what.starts_with("duplicate key") {
        format!(
            "{what} at column {}: each key may appear once in an object",
            e.column()
        )
    } else {
        format!("not valid JSON: {what} at column {}", e.column())
    }
}

/// A [`Value`] whose objects hold each key once.
struct Strict(Value);

impl<'de> Deserialize<'de> for Strict {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::Number(v.into()))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::Number(v.into()))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Value, E> {
        // serde_json itself refuses non-finite numbers ("number out of range").
        Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom("number out of range"))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        Strict::deserialize(d).map(|s| s.0)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "duplicate key \"{}\"",
                    excerpt(&key)
                )));
            }
            let Strict(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

/// The most characters of user input quoted in a message.
const EXCERPT_CHARS: usize = 64;

/// `text` as it may appear in a message: whole when short, else its start and
/// its length, so a 10 MB bad value does not come back in the error reply.
pub fn excerpt(text: &str) -> String {
    let n = text.chars().count();
    if n <= EXCERPT_CHARS {
        return text.to_owned();
    }
    let head: String = text.chars().take(EXCERPT_CHARS - 16).collect();
    format!("{head}... ({n} characters)")
}

/// A JSON value as it may appear in a message (see [`excerpt`]).
pub fn excerpt_value(v: &Value) -> String {
    excerpt(&v.to_string())
}

/// Cuts every long string and key inside `v` to an excerpt. Used before
/// handing a value to a serde deserializer whose messages quote strings in
/// full: no long string is a valid value or key of the tables read that way
/// (the mechanism keys are short names and their values numbers), so only the
/// message changes.
pub fn shorten_strings(v: Value) -> Value {
    match v {
        Value::String(s) if s.chars().count() > EXCERPT_CHARS => Value::String(excerpt(&s)),
        Value::Array(items) => Value::Array(items.into_iter().map(shorten_strings).collect()),
        Value::Object(map) => Value::Object(shorten_map(map)),
        other => other,
    }
}

/// [`shorten_strings`] on each key and value of an object.
pub fn shorten_map(map: Map<String, Value>) -> Map<String, Value> {
    map.into_iter()
        .map(|(k, v)| {
            let k = if k.chars().count() > EXCERPT_CHARS {
                excerpt(&k)
            } else {
                k
            };
            (k, shorten_strings(v))
        })
        .collect()
}
