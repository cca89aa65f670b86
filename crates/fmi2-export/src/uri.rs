//! Decoding `fmuResourceLocation` (RFC 3986 `file` URIs) into a path.
//!
//! Accepted forms: `file:///abs/path`, `file://localhost/abs/path`,
//! `file:/abs/path`; `%XX` escapes are decoded (as UTF-8 bytes). Any other
//! scheme or host, a bad escape or non-UTF-8 bytes is an error naming the URI.

use std::path::PathBuf;

/// Why a resource URI was not understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum UriError {
    /// Not a `file:` URI.
    #[error("resource location {0:?} is not a file: URI")]
    NotFile(String),
    /// A host other than empty or `localhost`.
    #[error("resource location {0:?} names a remote host")]
    RemoteHost(String),
    /// A `%` not followed by two hex digits, or decoded bytes not UTF-8.
    #[error("resource location {0:?} has an invalid percent-escape")]
    BadEscape(String),
}

/// Decode a `file:` URI into a local path.
pub fn file_uri_to_path(uri: &str) -> Result<PathBuf, UriError> {
    let rest = uri
        .strip_prefix("file:")
        .or_else(|| uri.strip_prefix("FILE:"))
        .ok_or_else(|| UriError::NotFile(uri.to_string()))?;
    let path = if let Some(authority_and_path) = rest.strip_prefix("//") {
        let slash = authority_and_path
            .find('/')
            .unwrap_or(authority_and_path.len());
        let host = &authority_and_path[..slash];
        if !host.is_empty() && !host.eq_ignore_ascii_case("localhost") {
            return Err(UriError::RemoteHost(uri.to_string()));
        }
        &authority_and_path[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(UriError::NotFile(uri.to_string()));
    }
    Ok(PathBuf::from(
        percent_decode(path).ok_or_else(|| UriError::BadEscape(uri.to_string()))?,
    ))
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_three_forms_and_escapes() {
        for uri in [
            "file:///tmp/my%20fmu/resources",
            "file://localhost/tmp/my%20fmu/resources",
            "file:/tmp/my%20fmu/resources",
        ] {
            assert_eq!(
                file_uri_to_path(uri).unwrap(),
                PathBuf::from("/tmp/my fmu/resources")
            );
        }
        assert_eq!(
            file_uri_to_path("file:///t/%C3%A9t%c3%a9%25").unwrap(),
            PathBuf::from("/t/été%")
        );
    }

    #[test]
    fn refuses_other_schemes_hosts_and_bad_escapes() {
        assert!(matches!(
            file_uri_to_path("http://x/y"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            file_uri_to_path("file://server/y"),
            Err(UriError::RemoteHost(_))
        ));
        assert!(matches!(
            file_uri_to_path("file:///a%2"),
            Err(UriError::BadEscape(_))
        ));
        assert!(matches!(
            file_uri_to_path("file:///a%zz"),
            Err(UriError::BadEscape(_))
        ));
        assert!(matches!(
            file_uri_to_path("file:///a%ff"),
            Err(UriError::BadEscape(_))
        ));
        assert!(matches!(
            file_uri_to_path("file:relative"),
            Err(UriError::NotFile(_))
        ));
    }
}
