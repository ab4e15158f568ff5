//! URI references inside files (glTF buffers and images): `%XX` escapes decoded.

/// Decodes the `%XX` escapes of a URI reference (RFC 3986 §2.1) into the bytes they stand for,
/// read as UTF-8 (invalid sequences replaced); a `%` not followed by two hex digits stays.
pub(crate) fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escaped = (bytes[i] == b'%' && i + 2 < bytes.len())
            .then(|| std::str::from_utf8(&bytes[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok()))
            .flatten();
        if let Some(v) = escaped {
            out.push(v);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::percent_decode;

    #[test]
    fn escapes_decode_to_their_bytes_and_the_rest_stays() {
        assert_eq!(percent_decode("My%20Files/tex.png"), "My Files/tex.png");
        assert_eq!(percent_decode("caf%C3%A9.bin"), "café.bin");
        assert_eq!(percent_decode("100%25.png"), "100%.png");
        assert_eq!(percent_decode("a%2"), "a%2", "too short");
        assert_eq!(percent_decode("a%zz"), "a%zz", "not hex");
        assert_eq!(percent_decode("%"), "%");
    }
}
