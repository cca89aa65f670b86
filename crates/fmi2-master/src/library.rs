//! Loading an FMU's shared library and resolving its FMI 2.0 or FMI 3.0 functions.
//!
//! FMI 2.0: `binaries/linux64/<modelIdentifier>.so`; FMI 3.0:
//! `binaries/<arch>-linux/<modelIdentifier>.so` (the FMI 3.0 platform tuple, e.g.
//! `x86_64-linux`), whose `fmi3GetVersion()` must start with `3.`. For FMI 3.0 the functions
//! the master always calls (instantiate, initialisation, doStep, terminate, reset, free,
//! debug logging) are required; the typed get/set functions, FMU state, serialization and
//! output derivatives are resolved when present and named in the error when a call needs an
//! absent one.
//!
//! The functions the Co-Simulation master always calls are *required*: a
//! missing one refuses the FMU with an error naming it. The capability
//! functions (FMU state, serialization, directional derivatives, input/output
//! derivatives, cancel and status queries) are resolved when present and
//! reported by name when a caller needs one that is absent. The binary must
//! report `fmi2GetVersion() == "2.0"` and `fmi2GetTypesPlatform() ==
//! "default"`. Function pointer
//! types come from `fmi-sys` (bindgen of the standard headers).

use std::path::{Path, PathBuf};

use fmi_sys::fmi2 as sys;
use fmi_sys::fmi3 as sys3;

use super::description::FmiVersion;
use super::exit_teardown::Binary;

/// Why a library could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// `binaries/linux64/<id>.so` is absent.
    #[error("the FMU has no binary for this platform: {path} does not exist")]
    MissingBinary {
        /// Expected path.
        path: PathBuf,
    },
    /// dlopen failed.
    #[error("cannot load {path}: {reason}")]
    Load {
        /// The library.
        path: PathBuf,
        /// The loader's message.
        reason: String,
    },
    /// The binary reports another FMI version or types platform.
    #[error("the FMU binary {path} reports {what} {found:?}, expected {expected:?}")]
    Mismatch {
        /// The library.
        path: PathBuf,
        /// `fmi2GetVersion` or `fmi2GetTypesPlatform`.
        what: &'static str,
        /// What it returned.
        found: String,
        /// What the master needs.
        expected: &'static str,
    },
    /// A required function is not exported.
    #[error("the FMU binary {path} does not export the required function {function}")]
    MissingFunction {
        /// The library.
        path: PathBuf,
        /// The function name.
        function: &'static str,
    },
}

/// `e` and its sources, `: `-separated (libloading puts dlerror() in the source).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(src) = cur {
        s.push_str(": ");
        s.push_str(&src.to_string());
        cur = src.source();
    }
    s
}

/// Load a shared library into the process with `RTLD_GLOBAL`, so that the
/// symbols it defines are visible to FMU binaries loaded afterwards, and keep
/// it loaded for the life of the process. This is what FMUs that expect a
/// host runtime need (e.g. pythonfmu FMUs, whose binary uses the Python C
/// API from the process: preload `libpython3.x.so`).
pub fn preload_global(path: &Path) -> Result<(), LibraryError> {
    use libloading::os::unix::{Library as UnixLibrary, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: loading runs the library's initialisers; the user named it.
    let lib = unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }.map_err(|e| {
        LibraryError::Load {
            path: path.to_path_buf(),
            reason: error_chain(&e),
        }
    })?;
    // Never unloaded: FMUs loaded later may depend on its symbols.
    std::mem::forget(lib);
    Ok(())
}

/// The platform directory under `binaries/` of an FMI 2.0 FMU.
pub const PLATFORM: &str = "linux64";

/// The platform directory under `binaries/` of an FMI 3.0 FMU (the FMI 3.0 platform tuple).
#[cfg(target_arch = "x86_64")]
pub const PLATFORM3: &str = "x86_64-linux";
/// The platform directory under `binaries/` of an FMI 3.0 FMU (the FMI 3.0 platform tuple).
#[cfg(target_arch = "aarch64")]
pub const PLATFORM3: &str = "aarch64-linux";
/// The platform directory under `binaries/` of an FMI 3.0 FMU (the FMI 3.0 platform tuple).
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
pub const PLATFORM3: &str = "unknown-linux";

/// The shared-library path of `model_identifier` inside an extracted FMU of `version`.
pub fn binary_path(root: &Path, model_identifier: &str, version: FmiVersion) -> PathBuf {
    let platform = match version {
        FmiVersion::V2 => PLATFORM,
        FmiVersion::V3 => PLATFORM3,
    };
    root.join("binaries")
        .join(platform)
        .join(format!("{model_identifier}.so"))
}

/// The resolved FMI 2.0 functions of one loaded library. Required functions
/// are stored as `Some`; optional ones may be `None`.
#[allow(missing_docs)]
#[derive(Clone, Copy, Default)]
pub struct Functions {
    pub get_types_platform: sys::fmi2GetTypesPlatformTYPE,
    pub get_version: sys::fmi2GetVersionTYPE,
    pub set_debug_logging: sys::fmi2SetDebugLoggingTYPE,
    pub instantiate: sys::fmi2InstantiateTYPE,
    pub free_instance: sys::fmi2FreeInstanceTYPE,
    pub setup_experiment: sys::fmi2SetupExperimentTYPE,
    pub enter_initialization_mode: sys::fmi2EnterInitializationModeTYPE,
    pub exit_initialization_mode: sys::fmi2ExitInitializationModeTYPE,
    pub terminate: sys::fmi2TerminateTYPE,
    pub reset: sys::fmi2ResetTYPE,
    pub get_real: sys::fmi2GetRealTYPE,
    pub get_integer: sys::fmi2GetIntegerTYPE,
    pub get_boolean: sys::fmi2GetBooleanTYPE,
    pub get_string: sys::fmi2GetStringTYPE,
    pub set_real: sys::fmi2SetRealTYPE,
    pub set_integer: sys::fmi2SetIntegerTYPE,
    pub set_boolean: sys::fmi2SetBooleanTYPE,
    pub set_string: sys::fmi2SetStringTYPE,
    pub do_step: sys::fmi2DoStepTYPE,
    // Optional (capability-dependent).
    pub get_fmu_state: sys::fmi2GetFMUstateTYPE,
    pub set_fmu_state: sys::fmi2SetFMUstateTYPE,
    pub free_fmu_state: sys::fmi2FreeFMUstateTYPE,
    pub serialized_fmu_state_size: sys::fmi2SerializedFMUstateSizeTYPE,
    pub serialize_fmu_state: sys::fmi2SerializeFMUstateTYPE,
    pub deserialize_fmu_state: sys::fmi2DeSerializeFMUstateTYPE,
    pub get_directional_derivative: sys::fmi2GetDirectionalDerivativeTYPE,
    pub set_real_input_derivatives: sys::fmi2SetRealInputDerivativesTYPE,
    pub get_real_output_derivatives: sys::fmi2GetRealOutputDerivativesTYPE,
    pub cancel_step: sys::fmi2CancelStepTYPE,
    pub get_status: sys::fmi2GetStatusTYPE,
    pub get_real_status: sys::fmi2GetRealStatusTYPE,
    pub get_integer_status: sys::fmi2GetIntegerStatusTYPE,
    pub get_boolean_status: sys::fmi2GetBooleanStatusTYPE,
    pub get_string_status: sys::fmi2GetStringStatusTYPE,
}

/// The resolved FMI 3.0 Co-Simulation functions of one loaded library; required ones are
/// `Some`.
#[allow(missing_docs)]
#[derive(Clone, Copy, Default)]
pub struct Functions3 {
    pub get_version: sys3::fmi3GetVersionTYPE,
    pub set_debug_logging: sys3::fmi3SetDebugLoggingTYPE,
    pub instantiate_co_simulation: sys3::fmi3InstantiateCoSimulationTYPE,
    pub free_instance: sys3::fmi3FreeInstanceTYPE,
    pub enter_initialization_mode: sys3::fmi3EnterInitializationModeTYPE,
    pub exit_initialization_mode: sys3::fmi3ExitInitializationModeTYPE,
    pub terminate: sys3::fmi3TerminateTYPE,
    pub reset: sys3::fmi3ResetTYPE,
    pub do_step: sys3::fmi3DoStepTYPE,
    // Optional (type- or capability-dependent).
    pub get_float32: sys3::fmi3GetFloat32TYPE,
    pub get_float64: sys3::fmi3GetFloat64TYPE,
    pub get_int8: sys3::fmi3GetInt8TYPE,
    pub get_uint8: sys3::fmi3GetUInt8TYPE,
    pub get_int16: sys3::fmi3GetInt16TYPE,
    pub get_uint16: sys3::fmi3GetUInt16TYPE,
    pub get_int32: sys3::fmi3GetInt32TYPE,
    pub get_uint32: sys3::fmi3GetUInt32TYPE,
    pub get_int64: sys3::fmi3GetInt64TYPE,
    pub get_uint64: sys3::fmi3GetUInt64TYPE,
    pub get_boolean: sys3::fmi3GetBooleanTYPE,
    pub get_string: sys3::fmi3GetStringTYPE,
    pub set_float32: sys3::fmi3SetFloat32TYPE,
    pub set_float64: sys3::fmi3SetFloat64TYPE,
    pub set_int8: sys3::fmi3SetInt8TYPE,
    pub set_uint8: sys3::fmi3SetUInt8TYPE,
    pub set_int16: sys3::fmi3SetInt16TYPE,
    pub set_uint16: sys3::fmi3SetUInt16TYPE,
    pub set_int32: sys3::fmi3SetInt32TYPE,
    pub set_uint32: sys3::fmi3SetUInt32TYPE,
    pub set_int64: sys3::fmi3SetInt64TYPE,
    pub set_uint64: sys3::fmi3SetUInt64TYPE,
    pub set_boolean: sys3::fmi3SetBooleanTYPE,
    pub set_string: sys3::fmi3SetStringTYPE,
    pub get_fmu_state: sys3::fmi3GetFMUStateTYPE,
    pub set_fmu_state: sys3::fmi3SetFMUStateTYPE,
    pub free_fmu_state: sys3::fmi3FreeFMUStateTYPE,
    pub serialized_fmu_state_size: sys3::fmi3SerializedFMUStateSizeTYPE,
    pub serialize_fmu_state: sys3::fmi3SerializeFMUStateTYPE,
    pub deserialize_fmu_state: sys3::fmi3DeserializeFMUStateTYPE,
    pub get_output_derivatives: sys3::fmi3GetOutputDerivativesTYPE,
}

/// A loaded FMU shared library with its resolved functions.
pub struct Library {
    path: PathBuf,
    version: FmiVersion,
    /// FMI 2.0 functions (all `None` for an FMI 3.0 library).
    functions: Functions,
    /// FMI 3.0 functions (all `None` for an FMI 2.0 library).
    functions3: Functions3,
    // Dropped last: the function pointers above point into it.
    binary: Binary,
}

impl std::fmt::Debug for Library {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Library").field("path", &self.path).finish()
    }
}

impl Library {
    /// Load the binary of an FMU of `version` and resolve its functions.
    pub fn load_version(
        root: &Path,
        model_identifier: &str,
        version: FmiVersion,
    ) -> Result<Self, LibraryError> {
        match version {
            FmiVersion::V2 => Self::load(root, model_identifier),
            FmiVersion::V3 => Self::load3(root, model_identifier),
        }
    }

    fn open(path: &Path) -> Result<libloading::Library, LibraryError> {
        if !path.is_file() {
            return Err(LibraryError::MissingBinary {
                path: path.to_path_buf(),
            });
        }
        // SAFETY: loading runs the library's initialisers; an FMU binary is
        // trusted code by the nature of co-simulation (the archive was checked).
        unsafe { libloading::Library::new(path) }.map_err(|e| LibraryError::Load {
            path: path.to_path_buf(),
            reason: error_chain(&e),
        })
    }

    /// Load `binaries/<arch>-linux/<model_identifier>.so` under `root` and resolve its FMI
    /// 3.0 Co-Simulation functions.
    pub fn load3(root: &Path, model_identifier: &str) -> Result<Self, LibraryError> {
        let path = binary_path(root, model_identifier, FmiVersion::V3);
        let lib = Self::open(&path)?;
        macro_rules! resolve {
            ($name:literal) => {{
                // SAFETY: the symbol is typed with the fmi-sys binding of the
                // FMI 3.0 header for this very function name.
                match unsafe { lib.get(concat!($name, "\0").as_bytes()) } {
                    Ok(sym) => *sym,
                    Err(_) => None,
                }
            }};
        }
        macro_rules! require {
            ($name:literal) => {{
                let f = resolve!($name);
                if f.is_none() {
                    return Err(LibraryError::MissingFunction {
                        path: path.clone(),
                        function: $name,
                    });
                }
                f
            }};
        }
        let functions3 = Functions3 {
            get_version: require!("fmi3GetVersion"),
            set_debug_logging: require!("fmi3SetDebugLogging"),
            instantiate_co_simulation: require!("fmi3InstantiateCoSimulation"),
            free_instance: require!("fmi3FreeInstance"),
            enter_initialization_mode: require!("fmi3EnterInitializationMode"),
            exit_initialization_mode: require!("fmi3ExitInitializationMode"),
            terminate: require!("fmi3Terminate"),
            reset: require!("fmi3Reset"),
            do_step: require!("fmi3DoStep"),
            get_float32: resolve!("fmi3GetFloat32"),
            get_float64: resolve!("fmi3GetFloat64"),
            get_int8: resolve!("fmi3GetInt8"),
            get_uint8: resolve!("fmi3GetUInt8"),
            get_int16: resolve!("fmi3GetInt16"),
            get_uint16: resolve!("fmi3GetUInt16"),
            get_int32: resolve!("fmi3GetInt32"),
            get_uint32: resolve!("fmi3GetUInt32"),
            get_int64: resolve!("fmi3GetInt64"),
            get_uint64: resolve!("fmi3GetUInt64"),
            get_boolean: resolve!("fmi3GetBoolean"),
            get_string: resolve!("fmi3GetString"),
            set_float32: resolve!("fmi3SetFloat32"),
            set_float64: resolve!("fmi3SetFloat64"),
            set_int8: resolve!("fmi3SetInt8"),
            set_uint8: resolve!("fmi3SetUInt8"),
            set_int16: resolve!("fmi3SetInt16"),
            set_uint16: resolve!("fmi3SetUInt16"),
            set_int32: resolve!("fmi3SetInt32"),
            set_uint32: resolve!("fmi3SetUInt32"),
            set_int64: resolve!("fmi3SetInt64"),
            set_uint64: resolve!("fmi3SetUInt64"),
            set_boolean: resolve!("fmi3SetBoolean"),
            set_string: resolve!("fmi3SetString"),
            get_fmu_state: resolve!("fmi3GetFMUState"),
            set_fmu_state: resolve!("fmi3SetFMUState"),
            free_fmu_state: resolve!("fmi3FreeFMUState"),
            serialized_fmu_state_size: resolve!("fmi3SerializedFMUStateSize"),
            serialize_fmu_state: resolve!("fmi3SerializeFMUState"),
            deserialize_fmu_state: resolve!("fmi3DeserializeFMUState"),
            get_output_derivatives: resolve!("fmi3GetOutputDerivatives"),
        };
        let library = Self {
            path,
            version: FmiVersion::V3,
            functions: Functions::default(),
            functions3,
            binary: Binary::new(lib),
        };
        let version = library.version();
        if !version.starts_with("3.") {
            return Err(LibraryError::Mismatch {
                path: library.path.clone(),
                what: "fmi3GetVersion",
                found: version,
                expected: "3.x",
            });
        }
        Ok(library)
    }

    /// Load `binaries/linux64/<model_identifier>.so` under `root` and resolve
    /// its FMI 2.0 functions.
    pub fn load(root: &Path, model_identifier: &str) -> Result<Self, LibraryError> {
        let path = binary_path(root, model_identifier, FmiVersion::V2);
        let lib = Self::open(&path)?;
        macro_rules! resolve {
            ($name:literal) => {{
                // SAFETY: the symbol is typed with the fmi-sys binding of the
                // FMI 2.0 header for this very function name.
                match unsafe { lib.get(concat!($name, "\0").as_bytes()) } {
                    Ok(sym) => *sym,
                    Err(_) => None,
                }
            }};
        }
        macro_rules! require {
            ($name:literal) => {{
                let f = resolve!($name);
                if f.is_none() {
                    return Err(LibraryError::MissingFunction {
                        path: path.clone(),
                        function: $name,
                    });
                }
                f
            }};
        }
        let functions = Functions {
            get_types_platform: require!("fmi2GetTypesPlatform"),
            get_version: require!("fmi2GetVersion"),
            set_debug_logging: require!("fmi2SetDebugLogging"),
            instantiate: require!("fmi2Instantiate"),
            free_instance: require!("fmi2FreeInstance"),
            setup_experiment: require!("fmi2SetupExperiment"),
            enter_initialization_mode: require!("fmi2EnterInitializationMode"),
            exit_initialization_mode: require!("fmi2ExitInitializationMode"),
            terminate: require!("fmi2Terminate"),
            reset: require!("fmi2Reset"),
            get_real: require!("fmi2GetReal"),
            get_integer: require!("fmi2GetInteger"),
            get_boolean: require!("fmi2GetBoolean"),
            get_string: require!("fmi2GetString"),
            set_real: require!("fmi2SetReal"),
            set_integer: require!("fmi2SetInteger"),
            set_boolean: require!("fmi2SetBoolean"),
            set_string: require!("fmi2SetString"),
            do_step: require!("fmi2DoStep"),
            get_fmu_state: resolve!("fmi2GetFMUstate"),
            set_fmu_state: resolve!("fmi2SetFMUstate"),
            free_fmu_state: resolve!("fmi2FreeFMUstate"),
            serialized_fmu_state_size: resolve!("fmi2SerializedFMUstateSize"),
            serialize_fmu_state: resolve!("fmi2SerializeFMUstate"),
            deserialize_fmu_state: resolve!("fmi2DeSerializeFMUstate"),
            get_directional_derivative: resolve!("fmi2GetDirectionalDerivative"),
            set_real_input_derivatives: resolve!("fmi2SetRealInputDerivatives"),
            get_real_output_derivatives: resolve!("fmi2GetRealOutputDerivatives"),
            cancel_step: resolve!("fmi2CancelStep"),
            get_status: resolve!("fmi2GetStatus"),
            get_real_status: resolve!("fmi2GetRealStatus"),
            get_integer_status: resolve!("fmi2GetIntegerStatus"),
            get_boolean_status: resolve!("fmi2GetBooleanStatus"),
            get_string_status: resolve!("fmi2GetStringStatus"),
        };
        let library = Self {
            path,
            version: FmiVersion::V2,
            functions,
            functions3: Functions3::default(),
            binary: Binary::new(lib),
        };
        let version = library.version();
        if version != "2.0" {
            return Err(LibraryError::Mismatch {
                path: library.path.clone(),
                what: "fmi2GetVersion",
                found: version,
                expected: "2.0",
            });
        }
        let platform = library.types_platform();
        if platform != "default" {
            return Err(LibraryError::Mismatch {
                path: library.path.clone(),
                what: "fmi2GetTypesPlatform",
                found: platform,
                expected: "default",
            });
        }
        Ok(library)
    }

    /// `fmi2GetTypesPlatform()` of the binary.
    pub fn types_platform(&self) -> String {
        // SAFETY: fmi2GetTypesPlatform takes no arguments and returns a static C string.
        static_string(self.functions.get_types_platform.map(|f| unsafe { f() }))
    }

    /// The resolved FMI 2.0 functions (all `None` for an FMI 3.0 library).
    pub fn functions(&self) -> &Functions {
        &self.functions
    }

    /// The resolved FMI 3.0 functions (all `None` for an FMI 2.0 library).
    pub fn functions3(&self) -> &Functions3 {
        &self.functions3
    }

    /// The FMI version of the binary's functions.
    pub fn fmi_version(&self) -> FmiVersion {
        self.version
    }

    /// Whether the binary stays loaded until the process exits instead of being unloaded
    /// with this value: binaries with an exit-time teardown to run first (pythonfmu's,
    /// see `exit_teardown.rs`).
    pub fn stays_loaded(&self) -> bool {
        self.binary.kept_loaded()
    }

    /// The loaded file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `fmi2GetVersion()` (`fmi3GetVersion()`) of the binary.
    pub fn version(&self) -> String {
        match self.version {
            // SAFETY: fmi2GetVersion takes no arguments and returns a static C string.
            FmiVersion::V2 => static_string(self.functions.get_version.map(|f| unsafe { f() })),
            // SAFETY: fmi3GetVersion takes no arguments and returns a static C string.
            FmiVersion::V3 => static_string(self.functions3.get_version.map(|f| unsafe { f() })),
        }
    }
}

/// Copy a static C string returned by the FMU (empty if absent or NULL).
fn static_string(p: Option<*const std::ffi::c_char>) -> String {
    match p {
        Some(p) if !p.is_null() => {
            // SAFETY: non-null, NUL-terminated per the standard.
            unsafe { std::ffi::CStr::from_ptr(p) }
                .to_string_lossy()
                .into_owned()
        }
        _ => String::new(),
    }
}
