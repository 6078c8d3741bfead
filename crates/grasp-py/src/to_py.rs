//! A serde `Serializer` that builds the Python objects of a Rust result directly: the
//! same dicts, lists, ndarrays, floats, ints, strings and `None`s as
//! `json_to_py(py, &serde_json::to_value(x)?, numpy_floats)`, without the
//! `serde_json::Value` tree in between (a `String` per key, a `Vec` per array).
//!
//! The output mirrors serde_json's data model exactly (serde_json 1, built without
//! `preserve_order` or `arbitrary_precision`, so its maps are `BTreeMap`s):
//!
//! * structs and maps → `dict` with the keys in **sorted** (byte-wise `str`) order, a
//!   repeated key keeping its place and the last value (`BTreeMap::insert`); map keys as
//!   serde_json writes them (strings, integers and bools as text, finite floats as JSON
//!   text, unit variants by name, anything else an error);
//! * enums in serde's forms as serde_json builds them: unit variant → its name, newtype /
//!   tuple / struct variant → `{name: value}`; internally tagged and untagged enums need
//!   nothing here (their derived `Serialize` writes a struct or map);
//! * `None`, `()` and unit structs → `None`; `Some(x)` and newtype structs → `x`;
//! * integers → `int` (`i128`/`u128` outside the `u64`/`i64` ranges are an error, as in
//!   serde_json); `bool`, `str`, `char` → `bool`, `str`; bytes → a list of ints;
//! * a finite `f64`/`f32` → `float`; a non-finite one → `None` (serde_json's `null`).
//!
//! With `numpy_floats`, a non-empty sequence whose elements are all floats (finite, so a
//! `None` breaks it) is one float64 ndarray, and a non-empty sequence of such sequences of
//! one common length is a 2-D ndarray (C order); every other sequence is a list (so ints
//! and empty sequences stay lists). Without it the result is plain `json.loads` output.

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Mutex;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyString};
use serde::Serialize;
use serde::ser::{self, Impossible};

/// Python objects of `value`'s serde form, equal to
/// `json_to_py(py, &serde_json::to_value(value)?, numpy_floats)` (see the module docs).
pub fn to_py<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
    numpy_floats: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let ser = ValueSer {
        py,
        numpy: numpy_floats,
    };
    let built = value.serialize(ser).map_err(|e| e.0)?;
    Ok(built.into_object(py))
}

/// A serialisation error (a `ValueError`, or the Python error that occurred).
struct Error(PyErr);

impl fmt::Debug for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.0, f)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl std::error::Error for Error {}

impl ser::Error for Error {
    fn custom<M: fmt::Display>(msg: M) -> Self {
        Self(PyValueError::new_err(msg.to_string()))
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Self(e)
    }
}

type Result<T> = std::result::Result<T, Error>;

/// One serialised value. Floats and float vectors stay Rust values until it is known
/// whether they join an enclosing ndarray (a row of a 2-D array, an element of a 1-D one).
enum Built<'py> {
    /// A finite float (a non-finite one is `Obj(None)`).
    Float(f64),
    /// A non-empty sequence of finite floats (only with `numpy_floats`).
    Floats(Vec<f64>),
    Obj(Bound<'py, PyAny>),
}

impl<'py> Built<'py> {
    fn into_object(self, py: Python<'py>) -> Bound<'py, PyAny> {
        match self {
            Self::Float(x) => PyFloat::new(py, x).into_any(),
            Self::Floats(v) => PyArray1::from_slice(py, &v).into_any(),
            Self::Obj(o) => o,
        }
    }
}

#[derive(Clone, Copy)]
struct ValueSer<'py> {
    py: Python<'py>,
    numpy: bool,
}

impl<'py> ValueSer<'py> {
    fn int(self, i: i64) -> Result<Built<'py>> {
        let Ok(o) = i.into_pyobject(self.py);
        Ok(Built::Obj(o.into_any()))
    }

    fn uint(self, u: u64) -> Result<Built<'py>> {
        let Ok(o) = u.into_pyobject(self.py);
        Ok(Built::Obj(o.into_any()))
    }

    fn none(self) -> Result<Built<'py>> {
        Ok(Built::Obj(self.py.None().into_bound(self.py)))
    }

    fn float(self, x: f64) -> Result<Built<'py>> {
        if x.is_finite() {
            Ok(Built::Float(x))
        } else {
            self.none()
        }
    }

    fn seq(self, len: Option<usize>) -> SeqSer<'py> {
        SeqSer {
            ser: self,
            cap: len.unwrap_or(0),
            state: Seq::Empty,
        }
    }

    fn map(self, len: Option<usize>) -> MapSer<'py> {
        MapSer {
            ser: self,
            entries: Vec::with_capacity(len.unwrap_or(0)),
            next_key: None,
        }
    }

    /// `{key: value}` (serde_json's newtype, tuple and struct variants).
    fn single_entry(self, key: &str, value: Built<'py>) -> Result<Built<'py>> {
        let d = PyDict::new(self.py);
        d.set_item(PyString::new(self.py, key), value.into_object(self.py))?;
        Ok(Built::Obj(d.into_any()))
    }
}

impl<'py> ser::Serializer for ValueSer<'py> {
    type Ok = Built<'py>;
    type Error = Error;
    type SerializeSeq = SeqSer<'py>;
    type SerializeTuple = SeqSer<'py>;
    type SerializeTupleStruct = SeqSer<'py>;
    type SerializeTupleVariant = VariantSer<SeqSer<'py>>;
    type SerializeMap = MapSer<'py>;
    type SerializeStruct = MapSer<'py>;
    type SerializeStructVariant = VariantSer<MapSer<'py>>;

    fn serialize_bool(self, v: bool) -> Result<Built<'py>> {
        Ok(Built::Obj(PyBool::new(self.py, v).to_owned().into_any()))
    }
    fn serialize_i8(self, v: i8) -> Result<Built<'py>> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<Built<'py>> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<Built<'py>> {
        self.serialize_i64(v.into())
    }
    fn serialize_i64(self, v: i64) -> Result<Built<'py>> {
        self.int(v)
    }
    fn serialize_i128(self, v: i128) -> Result<Built<'py>> {
        if let Ok(u) = u64::try_from(v) {
            self.uint(u)
        } else if let Ok(i) = i64::try_from(v) {
            self.int(i)
        } else {
            Err(ser::Error::custom("number out of range"))
        }
    }
    fn serialize_u8(self, v: u8) -> Result<Built<'py>> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<Built<'py>> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<Built<'py>> {
        self.serialize_u64(v.into())
    }
    fn serialize_u64(self, v: u64) -> Result<Built<'py>> {
        self.uint(v)
    }
    fn serialize_u128(self, v: u128) -> Result<Built<'py>> {
        match u64::try_from(v) {
            Ok(u) => self.uint(u),
            Err(_) => Err(ser::Error::custom("number out of range")),
        }
    }
    fn serialize_f32(self, v: f32) -> Result<Built<'py>> {
        // serde_json: `Number::from_f32` (finite) widens to f64.
        self.float(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<Built<'py>> {
        self.float(v)
    }
    fn serialize_char(self, v: char) -> Result<Built<'py>> {
        self.serialize_str(v.encode_utf8(&mut [0; 4]))
    }
    fn serialize_str(self, v: &str) -> Result<Built<'py>> {
        Ok(Built::Obj(PyString::new(self.py, v).into_any()))
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<Built<'py>> {
        Ok(Built::Obj(
            PyList::new(self.py, v.iter().map(|&b| u64::from(b)))?.into_any(),
        ))
    }
    fn serialize_none(self) -> Result<Built<'py>> {
        self.none()
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<Built<'py>> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<Built<'py>> {
        self.none()
    }
    fn serialize_unit_struct(self, _name: &'static str) -> Result<Built<'py>> {
        self.none()
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
    ) -> Result<Built<'py>> {
        self.serialize_str(variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        value: &T,
    ) -> Result<Built<'py>> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<Built<'py>> {
        let v = value.serialize(self)?;
        self.single_entry(variant, v)
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<SeqSer<'py>> {
        Ok(self.seq(len))
    }
    fn serialize_tuple(self, len: usize) -> Result<SeqSer<'py>> {
        Ok(self.seq(Some(len)))
    }
    fn serialize_tuple_struct(self, _name: &'static str, len: usize) -> Result<SeqSer<'py>> {
        Ok(self.seq(Some(len)))
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeTupleVariant> {
        Ok(VariantSer {
            variant,
            inner: self.seq(Some(len)),
        })
    }
    fn serialize_map(self, len: Option<usize>) -> Result<MapSer<'py>> {
        Ok(self.map(len))
    }
    fn serialize_struct(self, _name: &'static str, len: usize) -> Result<MapSer<'py>> {
        Ok(self.map(Some(len)))
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStructVariant> {
        Ok(VariantSer {
            variant,
            inner: self.map(Some(len)),
        })
    }
    fn collect_str<T: fmt::Display + ?Sized>(self, value: &T) -> Result<Built<'py>> {
        self.serialize_str(&value.to_string())
    }
}

/// A sequence being built: it stays a float vector, or a list of equal-length float
/// vectors, for as long as its elements allow (the ndarray cases of `numpy_floats`).
enum Seq<'py> {
    Empty,
    Floats(Vec<f64>),
    /// Rows of one common length (each non-empty).
    Rows(Vec<Vec<f64>>),
    Mixed(Vec<Built<'py>>),
}

struct SeqSer<'py> {
    ser: ValueSer<'py>,
    cap: usize,
    state: Seq<'py>,
}

impl<'py> SeqSer<'py> {
    fn push(&mut self, b: Built<'py>) {
        let state = std::mem::replace(&mut self.state, Seq::Empty);
        self.state = match (state, b) {
            (Seq::Empty, Built::Float(x)) if self.ser.numpy => {
                let mut v = Vec::with_capacity(self.cap.max(1));
                v.push(x);
                Seq::Floats(v)
            }
            (Seq::Empty, Built::Floats(row)) => {
                let mut rows = Vec::with_capacity(self.cap.max(1));
                rows.push(row);
                Seq::Rows(rows)
            }
            (Seq::Floats(mut v), Built::Float(x)) => {
                v.push(x);
                Seq::Floats(v)
            }
            (Seq::Rows(mut rows), Built::Floats(row)) if row.len() == rows[0].len() => {
                rows.push(row);
                Seq::Rows(rows)
            }
            (state, b) => {
                let mut items = match state {
                    Seq::Empty => Vec::with_capacity(self.cap.max(1)),
                    Seq::Floats(v) => v.into_iter().map(Built::Float).collect(),
                    Seq::Rows(rows) => rows.into_iter().map(Built::Floats).collect(),
                    Seq::Mixed(items) => items,
                };
                items.push(b);
                Seq::Mixed(items)
            }
        };
    }

    fn finish(self) -> Result<Built<'py>> {
        let py = self.ser.py;
        Ok(match self.state {
            Seq::Empty => Built::Obj(PyList::empty(py).into_any()),
            Seq::Floats(v) => Built::Floats(v),
            Seq::Rows(rows) => Built::Obj(
                PyArray2::from_vec2(py, &rows)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?
                    .into_any(),
            ),
            Seq::Mixed(items) => Built::Obj(
                PyList::new(py, items.into_iter().map(|b| b.into_object(py)))?.into_any(),
            ),
        })
    }
}

impl<'py> ser::SerializeSeq for SeqSer<'py> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<()> {
        let b = value.serialize(self.ser)?;
        self.push(b);
        Ok(())
    }
    fn end(self) -> Result<Built<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeTuple for SeqSer<'py> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<()> {
        ser::SerializeSeq::serialize_element(self, value)
    }
    fn end(self) -> Result<Built<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeTupleStruct for SeqSer<'py> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<()> {
        ser::SerializeSeq::serialize_element(self, value)
    }
    fn end(self) -> Result<Built<'py>> {
        self.finish()
    }
}

/// A map or struct being built: its entries, sorted by key when it ends.
struct MapSer<'py> {
    ser: ValueSer<'py>,
    entries: Vec<(Cow<'static, str>, Built<'py>)>,
    next_key: Option<String>,
}

impl<'py> MapSer<'py> {
    fn finish(mut self) -> Result<Built<'py>> {
        let py = self.ser.py;
        // BTreeMap order; the sort is stable, so of repeated keys the last value is set
        // last (and Python keeps the key's first place, which is the same place).
        self.entries.sort_by(|a, b| a.0.cmp(&b.0));
        let d = PyDict::new(py);
        for (k, v) in self.entries {
            let key = match k {
                Cow::Borrowed(k) => static_key(py, k),
                Cow::Owned(k) => PyString::new(py, &k),
            };
            d.set_item(key, v.into_object(py))?;
        }
        Ok(Built::Obj(d.into_any()))
    }
}

/// Field names (`&'static str`, so the address identifies the text) as interned Python
/// strings, made once: no string creation and no hashing per key (a `str` caches its hash).
type KeyCache = HashMap<(usize, usize), Py<PyString>, BuildHasherDefault<AddrHasher>>;

static KEYS: Mutex<KeyCache> = Mutex::new(HashMap::with_hasher(BuildHasherDefault::new()));

fn static_key<'py>(py: Python<'py>, k: &'static str) -> Bound<'py, PyString> {
    let addr = (k.as_ptr() as usize, k.len());
    // The lock is never held while Python runs (no re-entry can deadlock on it).
    let lock = || {
        KEYS.lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    };
    if let Some(s) = lock().get(&addr) {
        return s.bind(py).clone();
    }
    let s = PyString::intern(py, k);
    lock().insert(addr, s.clone().unbind());
    s
}

/// A multiply-rotate hash of a (pointer, length) pair (FxHash's step).
#[derive(Default)]
struct AddrHasher(u64);

impl Hasher for AddrHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

impl<'py> ser::SerializeMap for MapSer<'py> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<()> {
        self.next_key = Some(key.serialize(KeySer)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<()> {
        let key = self
            .next_key
            .take()
            .ok_or_else(|| <Error as ser::Error>::custom("serialize_value before serialize_key"))?;
        let v = value.serialize(self.ser)?;
        self.entries.push((Cow::Owned(key), v));
        Ok(())
    }
    fn end(self) -> Result<Built<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeStruct for MapSer<'py> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<()> {
        let v = value.serialize(self.ser)?;
        self.entries.push((Cow::Borrowed(key), v));
        Ok(())
    }
    fn end(self) -> Result<Built<'py>> {
        self.finish()
    }
}

/// A tuple or struct variant: `{variant: [fields…]}` or `{variant: {fields…}}`.
struct VariantSer<S> {
    variant: &'static str,
    inner: S,
}

impl<'py> ser::SerializeTupleVariant for VariantSer<SeqSer<'py>> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<()> {
        ser::SerializeSeq::serialize_element(&mut self.inner, value)
    }
    fn end(self) -> Result<Built<'py>> {
        let ser = self.inner.ser;
        let v = self.inner.finish()?;
        ser.single_entry(self.variant, v)
    }
}

impl<'py> ser::SerializeStructVariant for VariantSer<MapSer<'py>> {
    type Ok = Built<'py>;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<()> {
        ser::SerializeStruct::serialize_field(&mut self.inner, key, value)
    }
    fn end(self) -> Result<Built<'py>> {
        let ser = self.inner.ser;
        let v = self.inner.finish()?;
        ser.single_entry(self.variant, v)
    }
}

/// Map keys as serde_json's `MapKeySerializer` writes them.
struct KeySer;

fn key_error() -> Error {
    ser::Error::custom("key must be a string")
}

/// `fn serialize_X(self, v: T) -> Result<String>` writing `v` as its `Display` text, for
/// the integer types (serde_json's map keys).
macro_rules! key_as_text {
    ($($name:ident: $ty:ty),* $(,)?) => {
        $(
            fn $name(self, v: $ty) -> Result<String> {
                Ok(v.to_string())
            }
        )*
    };
}

impl ser::Serializer for KeySer {
    type Ok = String;
    type Error = Error;
    type SerializeSeq = Impossible<String, Error>;
    type SerializeTuple = Impossible<String, Error>;
    type SerializeTupleStruct = Impossible<String, Error>;
    type SerializeTupleVariant = Impossible<String, Error>;
    type SerializeMap = Impossible<String, Error>;
    type SerializeStruct = Impossible<String, Error>;
    type SerializeStructVariant = Impossible<String, Error>;

    fn serialize_bool(self, v: bool) -> Result<String> {
        Ok(if v { "true" } else { "false" }.to_owned())
    }
    // Integer keys as their decimal text.
    key_as_text!(
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_i128: i128,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
        serialize_u128: u128,
    );
    fn serialize_f32(self, v: f32) -> Result<String> {
        // serde_json formats a finite float key as its JSON number text.
        if v.is_finite() {
            serde_json::to_string(&v).map_err(ser::Error::custom)
        } else {
            Err(ser::Error::custom("float key must be finite"))
        }
    }
    fn serialize_f64(self, v: f64) -> Result<String> {
        if v.is_finite() {
            serde_json::to_string(&v).map_err(ser::Error::custom)
        } else {
            Err(ser::Error::custom("float key must be finite"))
        }
    }
    fn serialize_char(self, v: char) -> Result<String> {
        Ok(v.to_string())
    }
    fn serialize_str(self, v: &str) -> Result<String> {
        Ok(v.to_owned())
    }
    fn serialize_bytes(self, _v: &[u8]) -> Result<String> {
        Err(key_error())
    }
    fn serialize_none(self) -> Result<String> {
        Err(key_error())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _value: &T) -> Result<String> {
        Err(key_error())
    }
    fn serialize_unit(self) -> Result<String> {
        Err(key_error())
    }
    fn serialize_unit_struct(self, _name: &'static str) -> Result<String> {
        Err(key_error())
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
    ) -> Result<String> {
        Ok(variant.to_owned())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        value: &T,
    ) -> Result<String> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _value: &T,
    ) -> Result<String> {
        Err(key_error())
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<Self::SerializeSeq> {
        Err(key_error())
    }
    fn serialize_tuple(self, _len: usize) -> Result<Self::SerializeTuple> {
        Err(key_error())
    }
    fn serialize_tuple_struct(
        self,
        _name: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleStruct> {
        Err(key_error())
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleVariant> {
        Err(key_error())
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<Self::SerializeMap> {
        Err(key_error())
    }
    fn serialize_struct(self, _name: &'static str, _len: usize) -> Result<Self::SerializeStruct> {
        Err(key_error())
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStructVariant> {
        Err(key_error())
    }
    fn collect_str<T: fmt::Display + ?Sized>(self, value: &T) -> Result<String> {
        Ok(value.to_string())
    }
}

/// The top-level keys of `value`'s serde form, which must be a struct (as
/// [`to_py`]'s dict has them: sorted, each once).
pub fn field_names<T: Serialize + ?Sized>(value: &T) -> PyResult<Vec<&'static str>> {
    // Keys are collected without touching Python (no `py` needed, no value serialised).
    let picked = value
        .serialize(FieldSer::<'_, '_> {
            want: None,
            ser: None,
        })
        .map_err(|e| e.0)?;
    let mut keys = picked.keys;
    keys.sort_unstable();
    keys.dedup();
    Ok(keys)
}

/// The Python object of field `key` of `value`'s serde form (a struct), exactly as it is
/// in [`to_py`]'s dict (a repeated key: its last value); `None` when there is no such key.
/// Only that field's value is serialised.
pub fn field_to_py<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
    key: &str,
    numpy_floats: bool,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    let picked = value
        .serialize(FieldSer {
            want: Some(key),
            ser: Some(ValueSer {
                py,
                numpy: numpy_floats,
            }),
        })
        .map_err(|e| e.0)?;
    Ok(picked.found.map(|b| b.into_object(py)))
}

/// The serializer of [`field_names`] (`want` = None) and [`field_to_py`]: it accepts only
/// a struct (through transparent wrappers) and serialises at most the wanted field.
struct FieldSer<'k, 'py> {
    want: Option<&'k str>,
    ser: Option<ValueSer<'py>>,
}

/// What [`FieldSer`] found: every key (names mode) or the wanted field's value.
struct Picked<'py> {
    keys: Vec<&'static str>,
    found: Option<Built<'py>>,
}

struct FieldPick<'k, 'py> {
    want: Option<&'k str>,
    ser: Option<ValueSer<'py>>,
    picked: Picked<'py>,
}

fn not_a_struct() -> Error {
    ser::Error::custom("the value is not a struct")
}

/// `fn serialize_X(self, v: T) -> Result<Picked>` failing with [`not_a_struct`].
macro_rules! refuse_scalars {
    ($($name:ident: $ty:ty),* $(,)?) => {
        $(
            fn $name(self, _v: $ty) -> Result<Picked<'py>> {
                Err(not_a_struct())
            }
        )*
    };
}

impl<'k, 'py> ser::Serializer for FieldSer<'k, 'py> {
    type Ok = Picked<'py>;
    type Error = Error;
    type SerializeSeq = Impossible<Picked<'py>, Error>;
    type SerializeTuple = Impossible<Picked<'py>, Error>;
    type SerializeTupleStruct = Impossible<Picked<'py>, Error>;
    type SerializeTupleVariant = Impossible<Picked<'py>, Error>;
    type SerializeMap = Impossible<Picked<'py>, Error>;
    type SerializeStruct = FieldPick<'k, 'py>;
    type SerializeStructVariant = Impossible<Picked<'py>, Error>;

    refuse_scalars!(
        serialize_bool: bool,
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_i128: i128,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
        serialize_u128: u128,
        serialize_f32: f32,
        serialize_f64: f64,
        serialize_char: char,
        serialize_str: &str,
        serialize_bytes: &[u8],
        serialize_unit_struct: &'static str,
    );
    fn serialize_none(self) -> Result<Picked<'py>> {
        Err(not_a_struct())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<Picked<'py>> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<Picked<'py>> {
        Err(not_a_struct())
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
    ) -> Result<Picked<'py>> {
        Err(not_a_struct())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        value: &T,
    ) -> Result<Picked<'py>> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _value: &T,
    ) -> Result<Picked<'py>> {
        Err(not_a_struct())
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<Self::SerializeSeq> {
        Err(not_a_struct())
    }
    fn serialize_tuple(self, _len: usize) -> Result<Self::SerializeTuple> {
        Err(not_a_struct())
    }
    fn serialize_tuple_struct(
        self,
        _name: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleStruct> {
        Err(not_a_struct())
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleVariant> {
        Err(not_a_struct())
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<Self::SerializeMap> {
        Err(not_a_struct())
    }
    fn serialize_struct(self, _name: &'static str, len: usize) -> Result<FieldPick<'k, 'py>> {
        Ok(FieldPick {
            want: self.want,
            ser: self.ser,
            picked: Picked {
                keys: if self.want.is_none() {
                    Vec::with_capacity(len)
                } else {
                    Vec::new()
                },
                found: None,
            },
        })
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStructVariant> {
        Err(not_a_struct())
    }
    fn collect_str<T: fmt::Display + ?Sized>(self, _value: &T) -> Result<Picked<'py>> {
        Err(not_a_struct())
    }
}

impl<'py> ser::SerializeStruct for FieldPick<'_, 'py> {
    type Ok = Picked<'py>;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<()> {
        match (self.want, self.ser) {
            (None, _) => self.picked.keys.push(key),
            (Some(want), Some(ser)) if want == key => {
                self.picked.found = Some(value.serialize(ser)?);
            }
            _ => {}
        }
        Ok(())
    }
    fn end(self) -> Result<Picked<'py>> {
        Ok(self.picked)
    }
}
